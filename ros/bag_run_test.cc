// ROS bags as run input. Truth from outside the bag reader: the same sequence as an EuRoC folder
// (our simulator's, scored against its ground-truth mesh, and a real EuRoC recording written to a
// bag by Debian's Python rosbag), and the exact error lines for bad bags.
#include "ros/bag_run.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "confmap/core/error.h"
#include "ros/messages.h"
#include "tests/support/cli.h"
#include "tests/support/real_data.h"

namespace confmap::ros1 {
namespace {

namespace fs = std::filesystem;
using T = SimulatedBagTopics;

sim::SimulatorOptions SmallLap() {
  sim::SimulatorOptions o;
  o.camera.width = 320;
  o.camera.height = 240;
  o.trajectory.frames = 10;
  o.mesh_resolution = 0.2;
  return o;
}

RunOptions MappingOptions() {
  RunOptions o;
  o.render_width = 256;
  o.mapper.threads = 2;
  return o;
}

// The simulated lap, as an EuRoC folder and as a bag, written once for all tests in this process.
struct Written {
  std::string euroc, bag_dir, bag;
};
const Written& SimulatedLap() {
  static const Written written = [] {
    Written w;
    const sim::SimulatorOptions o = SmallLap();
    const sim::Simulation sim = sim::MakeSimulation(o);
    w.euroc = testing::FreshTempDir("bag_euroc");
    sim::WriteEuroc(sim, o, w.euroc);
    w.bag_dir = testing::FreshTempDir("bag_sim");
    w.bag = WriteSimulationBag(sim, o, w.bag_dir).root;
    return w;
  }();
  return written;
}

RunOptions BagOptionsFor(const std::string& bag) {
  RunOptions o = MappingOptions();
  o.bag.path = bag;
  o.bag.left_topic = T::kLeftImage;
  o.bag.right_topic = T::kRightImage;
  o.bag.pose_topic = T::kOdometry;
  return o;
}

std::string ErrorOf(const RunOptions& options) {
  try {
    nlohmann::json report;
    ReadBagSequence(options, report);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(BagRun, SimulatedBagMapsLikeTheFolderByOdometryAndByTf) {
  const Written& lap = SimulatedLap();
  ASSERT_TRUE(fs::is_regular_file(lap.bag));
  ASSERT_FALSE(fs::exists(lap.bag + ".partial"));
  RunOptions folder = MappingOptions();
  folder.dataset = lap.euroc;
  const nlohmann::json reference = RunDataset(folder, testing::FreshTempDir("bag_ref_out"));
  ASSERT_TRUE(reference.contains("accuracy_mean_m"));

  RunOptions by_tf = BagOptionsFor(lap.bag);
  by_tf.bag.pose_topic.clear();
  by_tf.bag.tf_parent = T::kWorldFrame;
  by_tf.bag.tf_child = T::kLeftFrame;
  for (const RunOptions& options : {BagOptionsFor(lap.bag), by_tf}) {
    const std::string out = testing::FreshTempDir("bag_out");
    const nlohmann::json m = RunBag(options, out);
    const std::string what = m["bag"]["pose_source"].get<std::string>();
    EXPECT_EQ(m["frames"], reference["frames"]) << what;
    EXPECT_EQ(m["bag"]["frames_mapped"], 10) << what;
    EXPECT_EQ(m["bag"]["frames_outside_poses"], 0) << what;
    const double blocks = reference["map"]["blocks"].get<double>();
    EXPECT_NEAR(m["map"]["blocks"].get<double>(), blocks, 0.01 * blocks) << what;
    const double voxels = reference["map"]["surface_voxels"].get<double>();
    EXPECT_NEAR(m["map"]["surface_voxels"].get<double>(), voxels, 0.01 * voxels) << what;
    ASSERT_TRUE(m.contains("accuracy_mean_m")) << what << ": the ground-truth mesh beside the bag is used";
    EXPECT_NEAR(m["accuracy_mean_m"].get<double>(), reference["accuracy_mean_m"].get<double>(), 5e-4) << what;
    EXPECT_LT(m["accuracy_mean_m"].get<double>(), 0.02) << what;
    EXPECT_TRUE(fs::is_regular_file(out + "/mesh.ply") && fs::is_regular_file(out + "/metrics.json")) << what;
  }
}

// A copy of the simulated bag, beside it (with its ground truth), whose odometry messages for
// which spoil(k) holds get a zero quaternion (k counts them from 0). Returns the copy's path.
std::string BagWithSpoiledOdometry(const std::string& name, const std::function<bool(int)>& spoil) {
  const Written& lap = SimulatedLap();
  const std::string path = lap.bag_dir + "/" + name;
  rosbag::Bag in(lap.bag, rosbag::bagmode::Read), out(path, rosbag::bagmode::Write);
  int k = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    if (m.getTopic() != T::kOdometry) {
      out.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
      continue;
    }
    nav_msgs::Odometry odom = *m.instantiate<nav_msgs::Odometry>();
    if (spoil(k++)) odom.pose.pose.orientation.w = odom.pose.pose.orientation.x = odom.pose.pose.orientation.y =
        odom.pose.pose.orientation.z = 0.0;
    out.write(m.getTopic(), m.getTime(), odom);
  }
  return path;
}

// Zero quaternions in a bag's odometry are skipped and counted, and the frames they would have
// placed are left out rather than interpolated across the gap: the rest map as accurately as the
// clean bag (taken as rotations, they mapped at 145 mm). A bag with no rigid pose is refused by name.
TEST(BagRun, OdometryWithZeroQuaternionsIsSkippedAndCounted) {
  const std::string spoiled = BagWithSpoiledOdometry("spoiled.bag", [](int k) { return k % 3 == 1; });
  const nlohmann::json m = RunBag(BagOptionsFor(spoiled), testing::FreshTempDir("bag_spoiled_out"));
  EXPECT_EQ(m["bag"]["poses_rejected"], 3);
  EXPECT_EQ(m["bag"]["frames_mapped"], 7);  // the odometry is stamped with the images: one frame each
  EXPECT_EQ(m["bag"]["frames_outside_poses"], 3);
  ASSERT_TRUE(m.contains("accuracy_mean_m"));
  EXPECT_LT(m["accuracy_mean_m"].get<double>(), 0.02);
  const nlohmann::json clean = RunBag(BagOptionsFor(SimulatedLap().bag), testing::FreshTempDir("bag_clean_out"));
  EXPECT_EQ(clean["bag"]["poses_rejected"], 0);  // control

  const std::string none = BagWithSpoiledOdometry("no_rigid_pose.bag", [](int) { return true; });
  const std::string e = ErrorOf(BagOptionsFor(none));
  EXPECT_NE(e.find(none + ": topic /odom holds no rigid pose (10 with a zero, NaN or non-unit quaternion"), std::string::npos)
      << e;
}

// A real EuRoC recording (raw radtan images, body-frame Vicon poses) written to a bag by Debian's
// python3-rosbag as PNG CompressedImage and TransformStamped world → body: mapped with the Kalibr
// file's T_cam_imu, it must give the folder run's map.
TEST(BagRun, RealEurocBagFromPythonRosbagMapsLikeTheFolder) {
  CONFMAP_REQUIRE_REAL_DATA("euroc_v1_01_first40");
  const std::string euroc = testing::RealDataPath("euroc_v1_01_first40");
  const std::string calib = testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml");
  const std::string bag = testing::FreshTempDir("bag_real") + "/v1_01.bag";
  const testing::CommandResult written =
      testing::RunCommand(CONFMAP_ROS_PYTHON, std::string(CONFMAP_ROS_TEST_DIR) + "/euroc_to_bag.py " + euroc + " " + bag + " 8");
  ASSERT_EQ(written.exit_code, 0) << written.output;

  RunOptions folder = MappingOptions();
  folder.dataset = euroc;
  folder.calib = calib;
  folder.max_frames = 8;
  const nlohmann::json reference = RunDataset(folder, testing::FreshTempDir("bag_real_ref"));
  RunOptions from_bag = MappingOptions();
  from_bag.calib = calib;
  from_bag.bag.path = bag;
  from_bag.bag.left_topic = "/cam0/image_raw";
  from_bag.bag.right_topic = "/cam1/image_raw";
  from_bag.bag.pose_topic = "/vicon/body";
  const nlohmann::json m = RunBag(from_bag, testing::FreshTempDir("bag_real_out"));
  EXPECT_EQ(m["frames"], 8);
  EXPECT_GT(reference["map"]["blocks"].get<int>(), 50);
  EXPECT_EQ(m["map"]["blocks"], reference["map"]["blocks"]);
  EXPECT_EQ(m["map"]["surface_voxels"], reference["map"]["surface_voxels"]);
  EXPECT_EQ(m["bag"]["topics"]["/cam0/image_raw"], "sensor_msgs/CompressedImage");

  // Without --calib this bag has no camera: the line names the camera_info topic it looked for.
  RunOptions no_calib = from_bag;
  no_calib.calib.clear();
  const std::string e = ErrorOf(no_calib);
  EXPECT_NE(e.find(bag + ": no topic /cam0/camera_info for the camera"), std::string::npos) << e;
}

// Every encoding a driver publishes comes out as the grey image OpenCV makes of the same pixels.
TEST(BagMessages, ImagesOfEveryCommonEncodingBecomeOpenCvsGrey) {
  cv::Mat bgr(48, 64, CV_8UC3);
  cv::randu(bgr, 0, 256);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std_msgs::Header header;
  auto max_difference = [&](const cv::Mat& a) { return cv::norm(a, grey, cv::NORM_INF); };
  EXPECT_EQ(max_difference(ToGrey(*cv_bridge::CvImage(header, "mono8", grey).toImageMsg(), "mono8")), 0);
  EXPECT_EQ(max_difference(ToGrey(*cv_bridge::CvImage(header, "bgr8", bgr).toImageMsg(), "bgr8")), 0);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  EXPECT_EQ(max_difference(ToGrey(*cv_bridge::CvImage(header, "rgb8", rgb).toImageMsg(), "rgb8")), 0);
  cv::Mat grey16;
  grey.convertTo(grey16, CV_16U, 257.0);  // 8-bit v as 16-bit v·257: cv_bridge scales it back
  EXPECT_LE(max_difference(ToGrey(*cv_bridge::CvImage(header, "mono16", grey16).toImageMsg(), "mono16")), 1);
  // A Bayer mosaic of a flat grey image demosaics to that grey.
  const cv::Mat flat(48, 64, CV_8U, cv::Scalar(117));
  const cv::Mat bayer = ToGrey(*cv_bridge::CvImage(header, "bayer_rggb8", flat).toImageMsg(), "bayer");
  EXPECT_LE(cv::norm(bayer, flat, cv::NORM_INF), 1);
  std::vector<uchar> png;
  cv::imencode(".png", grey, png);
  sensor_msgs::CompressedImage compressed;
  compressed.format = "png";
  compressed.data = png;
  EXPECT_EQ(max_difference(ToGrey(compressed, "png")), 0);
  compressed.data.resize(20);
  try {
    ToGrey(compressed, "/cam/image_raw/compressed");
    ADD_FAILURE() << "a cut PNG decoded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/cam/image_raw/compressed: cannot decode"), std::string::npos) << e.what();
  }
}

// Raw camera_info pairs as a ROS stereo driver publishes them (K, D, and the R, P of OpenCV's
// rectification) give back the rig they were made from: the real EuRoC Kalibr calibration.
TEST(BagMessages, RawCameraInfoPairsGiveBackTheirRealRig) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains/voxblox_euroc_camchain.yaml");
  const StereoCalibration rig = LoadStereoCalibration(testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml"));
  const cv::Size size(752, 480);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(cv::Mat(rig.cam0.K), rig.cam0.distortion, cv::Mat(rig.cam1.K), rig.cam1.distortion, size, cv::Mat(rig.R),
                    cv::Mat(rig.T), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
  auto info = [&](const CameraCalibration& cam, const cv::Mat& R, const cv::Mat& P) {
    sensor_msgs::CameraInfo m;
    m.width = size.width, m.height = size.height;
    m.distortion_model = "plumb_bob";
    m.D = cam.distortion;
    for (int i = 0; i < 9; ++i) m.K[i] = cam.K.val[i], m.R[i] = R.at<double>(i / 3, i % 3);
    for (int i = 0; i < 12; ++i) m.P[i] = P.at<double>(i / 4, i % 4);
    return m;
  };
  const StereoCalibration back = CalibrationFromCameraInfo(info(rig.cam0, R1, P1), info(rig.cam1, R2, P2), "camera_info");
  EXPECT_LT(cv::norm(cv::Mat(back.R), cv::Mat(rig.R), cv::NORM_INF), 1e-9);
  EXPECT_LT(cv::norm(cv::Mat(back.T), cv::Mat(rig.T), cv::NORM_INF), 1e-9);
  EXPECT_EQ(back.cam0.distortion, rig.cam0.distortion);
  EXPECT_LT(cv::norm(cv::Mat(back.cam1.K), cv::Mat(rig.cam1.K), cv::NORM_INF), 1e-12);
  // The same pair claimed rectified (D zero, R identity) is taken as the cameras of P instead.
  sensor_msgs::CameraInfo left = info(rig.cam0, R1, P1), right = info(rig.cam1, R2, P2);
  left.D.assign(5, 0.0), right.D.assign(5, 0.0);
  left.R = right.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const StereoCalibration rectified = CalibrationFromCameraInfo(left, right, "camera_info");
  EXPECT_NEAR(rectified.T[0], -cv::norm(cv::Mat(rig.T)), 1e-9);
  EXPECT_DOUBLE_EQ(rectified.cam0.K(0, 0), P1.at<double>(0, 0));
}

TEST(BagRun, BadBagsGetOneLineNamingTheBagAndTopic) {
  const Written& lap = SimulatedLap();
  RunOptions both = BagOptionsFor(lap.bag);
  both.bag.tf_parent = T::kWorldFrame;
  both.bag.tf_child = T::kLeftFrame;
  EXPECT_EQ(ErrorOf(both), lap.bag + ": give poses with --pose-topic or with --tf-frames, not both");
  RunOptions one_camera = BagOptionsFor(lap.bag);
  one_camera.bag.right_topic = one_camera.bag.left_topic;
  EXPECT_EQ(ErrorOf(one_camera), lap.bag + ": --left-topic and --right-topic are both " + one_camera.bag.left_topic +
                                     "; give the left and the right camera's topics");

  RunOptions missing = BagOptionsFor(lap.bag);
  missing.bag.left_topic = "/camera/left";
  std::string e = ErrorOf(missing);
  EXPECT_NE(e.find(lap.bag + ": no topic /camera/left (the bag has: "), std::string::npos) << e;
  EXPECT_NE(e.find("/stereo/left/image_raw (sensor_msgs/Image)"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;

  RunOptions wrong_type = BagOptionsFor(lap.bag);
  wrong_type.bag.right_topic = T::kOdometry;
  e = ErrorOf(wrong_type);
  EXPECT_NE(e.find("topic /odom holds nav_msgs/Odometry, expected sensor_msgs/Image or sensor_msgs/CompressedImage"),
            std::string::npos)
      << e;

  RunOptions bad_pose_type = BagOptionsFor(lap.bag);
  bad_pose_type.bag.pose_topic = T::kLeftInfo;
  e = ErrorOf(bad_pose_type);
  EXPECT_NE(e.find("holds sensor_msgs/CameraInfo, expected nav_msgs/Odometry"), std::string::npos) << e;

  RunOptions no_chain = BagOptionsFor(lap.bag);
  no_chain.bag.pose_topic.clear();
  no_chain.bag.tf_parent = T::kWorldFrame;
  no_chain.bag.tf_child = "sonar";
  e = ErrorOf(no_chain);
  EXPECT_NE(e.find("no TF chain from world to sonar"), std::string::npos) << e;

  // Poses that start after the last image: nothing to map, and the line says why.
  const std::string late = testing::FreshTempDir("bag_late") + "/late.bag";
  {
    rosbag::Bag bag(late, rosbag::bagmode::Write);
    const PinholeCamera camera{100, 100, 63.5, 47.5, 128, 96};
    for (int k = 0; k < 3; ++k) {
      const ::ros::Time t(1.0 + k);
      sensor_msgs::Image image;
      image.header.stamp = t;
      image.header.frame_id = T::kLeftFrame;
      image.width = 128, image.height = 96, image.step = 128, image.encoding = "mono8";
      image.data.assign(128 * 96, static_cast<uint8_t>(40 * k));
      bag.write(T::kLeftImage, t, image);
      bag.write(T::kRightImage, t, image);
      for (bool right : {false, true}) {
        sensor_msgs::CameraInfo info = RectifiedCameraInfo(camera, 0.1, right, T::kLeftFrame);
        info.header.stamp = t;
        bag.write(right ? T::kRightInfo : T::kLeftInfo, t, info);
      }
      nav_msgs::Odometry odom;
      odom.header.stamp = ::ros::Time(100.0 + k);
      odom.child_frame_id = T::kLeftFrame;
      odom.pose.pose.orientation.w = 1;
      bag.write(T::kOdometry, odom.header.stamp, odom);
    }
  }
  e = ErrorOf(BagOptionsFor(late));
  EXPECT_NE(e.find(late + ": none of the 3 image pairs lies within the poses of /odom"), std::string::npos) << e;

  // A bag cut short, as a recording that lost power leaves it.
  const std::string cut = testing::FreshTempDir("bag_cut") + "/cut.bag";
  {
    std::ifstream in(lap.bag, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 3));
  }
  e = ErrorOf(BagOptionsFor(cut));
  EXPECT_EQ(e.rfind(cut + ": ", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;

  e = ErrorOf(BagOptionsFor(lap.bag_dir + "/absent.bag"));
  EXPECT_NE(e.find("absent.bag: no such bag file"), std::string::npos) << e;
}

}  // namespace
}  // namespace confmap::ros1
