// ROS bags as run input. Truth from outside the bag reader: the same sequence as an EuRoC folder
// (our simulator's, scored against its ground-truth mesh, and a real EuRoC recording written to a
// bag by Debian's Python rosbag), and the exact error lines for bad bags.
#include "ros/bag_run.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <rosbag/bag.h>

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

TEST(BagRun, BadBagsGetOneLineNamingTheBagAndTopic) {
  const Written& lap = SimulatedLap();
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
