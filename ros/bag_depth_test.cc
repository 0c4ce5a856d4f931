// Depth bags as run input (`run --bag --depth-topic`), against truth from outside the bag reader:
// fuse-depth on the same simulated frames written as a TUM folder, the simulator's ground-truth
// mesh, and the exact error lines for bad depth bags.
#include <gtest/gtest.h>

#include <filesystem>

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/view.h>

#include "confmap/core/error.h"
#include "confmap/sim/dataset.h"
#include "ros/bag_run.h"
#include "ros/messages.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/io/ply.h"
#include "tests/support/cli.h"
#include "tests/support/real_data.h"

namespace confmap::ros1 {
namespace {

namespace fs = std::filesystem;
using T = SimulatedBagTopics;

sim::SimulatorOptions DepthLapOptions() {
  sim::SimulatorOptions o;
  o.camera.width = 320;
  o.camera.height = 240;
  o.trajectory.frames = 20;
  o.mesh_resolution = 0.2;
  o.depth_sensor.enabled = true;
  return o;
}

// The same depth lap as a TUM folder (fuse-depth's input) and as bags: 32FC1 metres with unit
// confidence, 16UC1 millimetres with the ZED convention, and from a depth camera of its own.
struct DepthLap {
  std::string tum, bag, bag_16uc1_zed, bag_offset;
  PinholeCamera camera;
};
const DepthLap& WrittenDepthLap() {
  static const DepthLap lap = [] {
    DepthLap w;
    sim::SimulatorOptions o = DepthLapOptions();
    o.format = sim::DatasetFormat::kTum;
    const sim::Simulation sim = sim::MakeSimulation(o);
    w.camera = sim.rig.camera;
    w.tum = testing::FreshTempDir("depth_tum");
    sim::WriteTum(sim, o, w.tum);
    o.format = sim::DatasetFormat::kRosbag;
    w.bag = WriteSimulationBag(sim, o, testing::FreshTempDir("depth_bag")).root;
    sim::SimulatorOptions zed = o;
    zed.depth_sensor.encoding = sim::DepthEncoding::k16UC1;
    zed.depth_sensor.confidence_convention = ConfidenceConvention::kZed;
    w.bag_16uc1_zed = WriteSimulationBag(sim::MakeSimulation(zed), zed, testing::FreshTempDir("depth_bag_zed")).root;
    sim::SimulatorOptions offset = o;
    offset.depth_sensor.offset_x = 0.05, offset.depth_sensor.offset_y = 0.08, offset.depth_sensor.offset_z = -0.02;
    offset.depth_sensor.tilt_deg = 12;
    w.bag_offset = WriteSimulationBag(sim::MakeSimulation(offset), offset, testing::FreshTempDir("depth_bag_offset")).root;
    return w;
  }();
  return lap;
}

// The run's defaults (which fuse-depth shares), so that only the input path differs.
RunOptions DepthRun(const std::string& bag, ConfidenceConvention convention = ConfidenceConvention::kUnit) {
  RunOptions o;
  o.render_width = 256;
  o.bag.path = bag;
  o.bag.depth_topic = T::kDepthImage;
  o.bag.confidence_topic = T::kConfidence;
  o.bag.confidence_convention = convention;
  o.bag.pose_topic = T::kOdometry;
  o.mapper.threads = 2;
  return o;
}

// `confmap fuse-depth`'s options for the TUM copy of the same frames.
RunOptions FuseDepthOptions(const std::string& tum, const PinholeCamera& camera) {
  RunOptions o;
  o.render_width = 256;
  o.tum.path = tum;
  o.tum.fx = camera.fx, o.tum.fy = camera.fy, o.tum.cx = camera.cx, o.tum.cy = camera.cy;
  o.mapper.threads = 2;
  return o;
}

void ExpectSameMap(const nlohmann::json& a, const nlohmann::json& b, const std::string& what) {
  EXPECT_EQ(a["frames"], b["frames"]) << what;
  const double blocks = b["map"]["blocks"].get<double>();
  EXPECT_NEAR(a["map"]["blocks"].get<double>(), blocks, 0.01 * blocks) << what;
  ASSERT_TRUE(a.contains("accuracy_mean_m") && b.contains("accuracy_mean_m")) << what;
  EXPECT_NEAR(a["accuracy_mean_m"].get<double>(), b["accuracy_mean_m"].get<double>(), 5e-4) << what;
}

// The bar of depth input: the depth bag maps the lap as fuse-depth maps the same frames (blocks
// within 1 %, accuracy within 0.5 mm), a 16UC1 bag with the ZED convention as the 32FC1 one with
// unit confidence, and the sensor's confidence is what makes the map good. Control: the same
// frames fused with every pixel at full confidence map clearly worse (the mismatches count).
TEST(BagDepth, DepthBagMapsLikeFuseDepthOnTheSameFramesInEveryEncoding) {
  const DepthLap& lap = WrittenDepthLap();
  const nlohmann::json fused = RunTum(FuseDepthOptions(lap.tum, lap.camera), testing::FreshTempDir("fd_out"));
  const std::string out = testing::FreshTempDir("depth_bag_out");
  const nlohmann::json m = RunBag(DepthRun(lap.bag), out);
  EXPECT_EQ(m["frames"], 20);
  EXPECT_EQ(m["bag"]["frames_mapped"], 20);
  EXPECT_EQ(m["bag"]["depth_frame"], T::kLeftFrame);
  EXPECT_EQ(m["depth_input"]["invalid_depth_pixels"], 0);
  ExpectSameMap(m, fused, "32FC1 bag against fuse-depth");
  // One job, one schema: fuse-depth writes no key that the bag's run lacks, but its depth input's.
  for (const auto& [key, value] : fused.items()) EXPECT_TRUE(key == "depth_input" || m.contains(key)) << key;
  EXPECT_LT(m["accuracy_mean_m"].get<double>(), 0.03);
  // The run's mesh thresholds keep what 20 frames confirm; every observed surface is still there.
  EXPECT_GT(m["completeness_unthresholded"].get<double>(), 0.5);
  for (const char* file : {"mesh.ply", "surface_voxels.ply", "trajectory.txt", "config.yaml", "metrics.json"})
    EXPECT_TRUE(fs::is_regular_file(out + "/" + file)) << file;

  const nlohmann::json zed = RunBag(DepthRun(lap.bag_16uc1_zed, ConfidenceConvention::kZed), testing::FreshTempDir("zed_out"));
  ExpectSameMap(zed, m, "16UC1 + zed bag against 32FC1 + unit");
  EXPECT_EQ(zed["bag"]["confidence_convention"], "zed");

  const std::string unweighted = testing::FreshTempDir("depth_tum_unweighted");
  fs::copy(lap.tum, unweighted, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::remove(unweighted + "/confidence.txt");
  const nlohmann::json plain = RunTum(FuseDepthOptions(unweighted, lap.camera), testing::FreshTempDir("fd_plain"));
  std::printf("accuracy: bag %.2f mm, fuse-depth %.2f mm, 16UC1/zed bag %.2f mm, without confidence %.2f mm\n",
              1e3 * m["accuracy_mean_m"].get<double>(), 1e3 * fused["accuracy_mean_m"].get<double>(),
              1e3 * zed["accuracy_mean_m"].get<double>(), 1e3 * plain["accuracy_mean_m"].get<double>());
  EXPECT_GT(plain["accuracy_mean_m"].get<double>(), m["accuracy_mean_m"].get<double>() + 1.5e-3);
}

// A depth camera of its own, 5–8 cm from the left camera and tilted 12°: its frame comes from the
// depth's header, and its pose through the bag's TF, whether the poses are odometry of the left
// camera (composed with /tf_static) or the TF tree (world → the depth frame). Both place every
// frame alike and map as well as the registered depth. Control: the odometry taken as the depth
// camera's own pose (the rig transform left out) maps clearly worse.
TEST(BagDepth, DepthFromACameraOfItsOwnIsPlacedThroughTf) {
  const DepthLap& lap = WrittenDepthLap();
  const nlohmann::json registered = RunBag(DepthRun(lap.bag), testing::FreshTempDir("reg_out"));
  const nlohmann::json by_odom = RunBag(DepthRun(lap.bag_offset), testing::FreshTempDir("offset_odom"));
  RunOptions tf = DepthRun(lap.bag_offset);
  tf.bag.pose_topic.clear();
  tf.bag.tf_parent = T::kWorldFrame;
  tf.bag.tf_child = T::kLeftFrame;
  const nlohmann::json by_tf = RunBag(tf, testing::FreshTempDir("offset_tf"));
  EXPECT_EQ(by_odom["bag"]["depth_frame"], T::kDepthFrame);
  EXPECT_EQ(by_tf["bag"]["pose_source"], std::string("tf world -> ") + T::kDepthFrame);
  ExpectSameMap(by_tf, by_odom, "TF against odometry + /tf_static");
  EXPECT_LT(by_odom["accuracy_mean_m"].get<double>(), registered["accuracy_mean_m"].get<double>() + 5e-3);

  // The control: the same sequence with the rig transform undone.
  nlohmann::json report;
  DepthSequence wrong = ReadBagDepthSequence(DepthRun(lap.bag_offset), report);
  sim::SimulatorOptions offset = DepthLapOptions();
  offset.format = sim::DatasetFormat::kRosbag;
  offset.depth_sensor.offset_x = 0.05, offset.depth_sensor.offset_y = 0.08, offset.depth_sensor.offset_z = -0.02;
  offset.depth_sensor.tilt_deg = 12;
  const Transform T_left_depth = sim::MakeSimulation(offset).T_left_depth();
  for (Transform& T_world_depth : wrong.T_world_cam) T_world_depth = T_world_depth * T_left_depth.inverse();
  const nlohmann::json r = MapSequence(wrong, DepthRun(lap.bag_offset), testing::FreshTempDir("offset_wrong"));
  ASSERT_TRUE(r.contains("accuracy_mean_m"));
  std::printf("accuracy: registered %.2f mm, own camera by odometry %.2f mm, by TF %.2f mm, rig transform left out %.2f mm\n",
              1e3 * registered["accuracy_mean_m"].get<double>(), 1e3 * by_odom["accuracy_mean_m"].get<double>(),
              1e3 * by_tf["accuracy_mean_m"].get<double>(), 1e3 * r["accuracy_mean_m"].get<double>());
  EXPECT_GT(r["accuracy_mean_m"].get<double>(), by_odom["accuracy_mean_m"].get<double>() + 0.01);
}

// A copy of the depth bag beside it (with its ground truth), each image passed through
// edit(topic, image) and dropped where that returns false; the depth camera_info is dropped where
// edit(its topic, a blank image) returns false.
template <class Edit>
std::string EditedBag(const std::string& name, Edit edit) {
  const std::string path = (fs::path(WrittenDepthLap().bag).parent_path() / name).string();
  rosbag::Bag in(WrittenDepthLap().bag, rosbag::bagmode::Read), out(path, rosbag::bagmode::Write);
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    if (const auto image = m.instantiate<sensor_msgs::Image>()) {
      sensor_msgs::Image copy = *image;
      if (edit(m.getTopic(), copy)) out.write(m.getTopic(), m.getTime(), copy);
    } else if (m.getTopic() != T::kDepthInfo || edit(m.getTopic(), *std::make_unique<sensor_msgs::Image>())) {
      out.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
    }
  }
  return path;
}

std::string RunError(const RunOptions& options) {
  try {
    RunBag(options, testing::FreshTempDir("depth_bad_out"));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Bad depth input: one line naming the bag, topic and what is wrong, and no output; NaN depth is
// not an error but counted in metrics.json (and left out of the map).
TEST(BagDepth, BadDepthBagsGetOneLineAndNanDepthIsCounted) {
  const std::string mono = EditedBag("mono.bag", [](const std::string& topic, sensor_msgs::Image& image) {
    if (topic == T::kDepthImage) {
      const cv::Mat grey(image.height, image.width, CV_8U, cv::Scalar(10));
      image = *cv_bridge::CvImage(image.header, "mono8", grey).toImageMsg();
    }
    return true;
  });
  std::string e = RunError(DepthRun(mono));
  EXPECT_NE(e.find(mono + ": /depth/image at 1.000000 s: encoding 'mono8' is not a depth encoding (32FC1 metres or "
                   "16UC1 millimetres)"),
            std::string::npos)
      << e;

  const std::string small = EditedBag("small.bag", [](const std::string& topic, sensor_msgs::Image& image) {
    if (topic == T::kConfidence) image = *cv_bridge::CvImage(image.header, "32FC1", cv::Mat(120, 160, CV_32F, 0.5f)).toImageMsg();
    return true;
  });
  e = RunError(DepthRun(small));
  EXPECT_NE(e.find(small + ": /confidence/image at 1.000000 s is 160x120, the camera_info 320x240"), std::string::npos) << e;

  const std::string no_info =
      EditedBag("no_info.bag", [](const std::string& topic, sensor_msgs::Image&) { return topic != T::kDepthInfo; });
  e = RunError(DepthRun(no_info));
  EXPECT_NE(e.find(no_info + ": no topic /depth/camera_info for the depth camera (the bag has: "), std::string::npos) << e;

  RunOptions both = DepthRun(WrittenDepthLap().bag);
  both.bag.left_topic = T::kLeftImage;
  both.bag.right_topic = T::kRightImage;
  EXPECT_EQ(RunError(both), WrittenDepthLap().bag + ": give --depth-topic or --left-topic/--right-topic, not both");
  for (const std::string& line : {e, RunError(both)}) EXPECT_EQ(line.find('\n'), std::string::npos) << line;

  int spoiled = 0;
  const std::string nan = EditedBag("nan.bag", [&spoiled](const std::string& topic, sensor_msgs::Image& image) {
    if (topic == T::kDepthImage && spoiled++ < 3) {
      cv::Mat depth = cv_bridge::toCvCopy(image, "32FC1")->image;
      depth(cv::Rect(0, 0, 10, 10)).setTo(std::numeric_limits<float>::quiet_NaN());
      image = *cv_bridge::CvImage(image.header, "32FC1", depth).toImageMsg();
    }
    return true;
  });
  const nlohmann::json m = RunBag(DepthRun(nan), testing::FreshTempDir("nan_out"));
  ASSERT_TRUE(m.contains("depth_input") && m.contains("accuracy_mean_m")) << m.dump(1);
  EXPECT_EQ(m["depth_input"]["invalid_depth_pixels"], 300);
  EXPECT_EQ(m["frames"], 20);
  EXPECT_LT(m["accuracy_mean_m"].get<double>(), 0.03);
}

// A bag whose depth and confidence images are each written twice (a driver that publishes twice):
// every stamp is mapped once, from its first image, the repeats are counted in metrics.json, and
// the map is the one of the bag without repeats (the control: the same frames, blocks, accuracy).
TEST(BagDepth, RepeatedStampsAreMappedOnceAndCounted) {
  const std::string path = (fs::path(WrittenDepthLap().bag).parent_path() / "repeated.bag").string();
  {
    rosbag::Bag in(WrittenDepthLap().bag, rosbag::bagmode::Read), out(path, rosbag::bagmode::Write);
    for (const rosbag::MessageInstance& m : rosbag::View(in)) {
      out.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
      if (m.getTopic() == T::kDepthImage || m.getTopic() == T::kConfidence)
        out.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
    }
  }
  const nlohmann::json once = RunBag(DepthRun(WrittenDepthLap().bag), testing::FreshTempDir("repeat_ref"));
  const nlohmann::json twice = RunBag(DepthRun(path), testing::FreshTempDir("repeat_out"));
  EXPECT_EQ(twice["bag"]["depth_images"], 20);
  EXPECT_EQ(twice["bag"]["depth_images_repeated"], 20);
  EXPECT_EQ(twice["bag"]["confidence_images_repeated"], 20);
  EXPECT_EQ(once["bag"]["depth_images_repeated"], 0);
  EXPECT_EQ(twice["frames"], once["frames"]);
  EXPECT_EQ(twice["map"]["blocks"], once["map"]["blocks"]);
  EXPECT_EQ(twice["accuracy_mean_m"], once["accuracy_mean_m"]);
}

// Real frames: a network's depth played by the real EuRoC pairs' own stereo depth and
// confidence (the rectified pairs through the stereo Mapper), written to a depth bag with the
// rectified camera's camera_info and its poses. The depth path must build the map the stereo
// path built from the same depth: blocks within 1 %, the mesh within 5 mm of the stereo one and
// covering it (measured: 0.00 mm, completeness 1.000). Control: the same bag read under the
// wrong confidence convention (zed: c = 1 − v/100) moves the surface (2.5 mm).
TEST(BagDepth, RealEurocStereoDepthAsADepthBagMapsLikeTheStereoPath) {
  CONFMAP_REQUIRE_REAL_DATA("euroc_v1_01_first40");
  const std::string dir = testing::FreshTempDir("depth_real");
  const testing::CommandResult written = testing::RunCommand(
      CONFMAP_ROS_PYTHON, std::string(CONFMAP_ROS_TEST_DIR) + "/euroc_to_bag.py " +
                              testing::RealDataPath("euroc_v1_01_first40") + " " + dir + "/stereo.bag 8");
  ASSERT_EQ(written.exit_code, 0) << written.output;
  RunOptions stereo;
  stereo.calib = testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml");
  stereo.bag.path = dir + "/stereo.bag";
  stereo.bag.left_topic = "/cam0/image_raw";
  stereo.bag.right_topic = "/cam1/image_raw";
  stereo.bag.pose_topic = "/vicon/body";
  stereo.mapper.threads = 2;
  nlohmann::json report;
  const StereoSequence sequence = ReadBagSequence(stereo, report);
  Mapper mapper(stereo.mapper, sequence.calibration, sequence.size);
  const StereoRig& rig = *mapper.rig();
  {
    rosbag::Bag bag(dir + "/depth.bag", rosbag::bagmode::Write);
    for (std::size_t i = 0; i < sequence.T_world_cam0.size(); ++i) {
      cv::Mat left, right;
      sequence.read(i, left, right);
      Mapper::PreparedPair pair = mapper.Prepare(left, right);
      std_msgs::Header header;
      header.stamp.fromSec(sequence.times[i]);
      header.frame_id = "cam0_rectified";
      bag.write(T::kDepthImage, header.stamp, *cv_bridge::CvImage(header, "32FC1", pair.stereo.depth).toImageMsg());
      bag.write(T::kConfidence, header.stamp, *cv_bridge::CvImage(header, "32FC1", pair.stereo.confidence).toImageMsg());
      sensor_msgs::CameraInfo info = RectifiedCameraInfo(rig.camera(), 0.0, false, header.frame_id);
      info.header = header;
      bag.write(T::kDepthInfo, header.stamp, info);
      nav_msgs::Odometry odom;
      odom.header = header;
      odom.header.frame_id = "world";
      odom.child_frame_id = header.frame_id;
      odom.pose.pose = ToPose(sequence.T_world_cam0[i] * rig.T_cam0_rect());
      bag.write(T::kOdometry, header.stamp, odom);
      mapper.Fuse(std::move(pair), sequence.T_world_cam0[i]);
    }
  }
  const Mesh stereo_mesh = mapper.ExtractMesh();
  ASSERT_GT(stereo_mesh.triangles.size(), 1000u);
  RunOptions depth;
  depth.render_width = 256;
  depth.mapper = stereo.mapper;
  depth.bag.path = dir + "/depth.bag";
  depth.bag.depth_topic = T::kDepthImage;
  depth.bag.confidence_topic = T::kConfidence;
  depth.bag.pose_topic = T::kOdometry;
  const std::string out = testing::FreshTempDir("depth_real_out");
  const nlohmann::json m = RunBag(depth, out);
  EXPECT_EQ(m["frames"], 8);
  const double blocks = static_cast<double>(mapper.tsdf().size());
  EXPECT_NEAR(m["map"]["blocks"].get<double>(), blocks, 0.01 * blocks);
  const MeshAccuracy against_stereo = EvaluateMesh(ReadPlyMesh(out + "/mesh.ply"), stereo_mesh, 0.02, 0.01);
  depth.bag.confidence_convention = ConfidenceConvention::kZed;
  const std::string wrong_out = testing::FreshTempDir("depth_real_zed");
  const nlohmann::json wrong = RunBag(depth, wrong_out);
  const MeshAccuracy wrong_against_stereo = EvaluateMesh(ReadPlyMesh(wrong_out + "/mesh.ply"), stereo_mesh, 0.02, 0.01);
  std::printf("real depth bag against the stereo path: mean %.2f mm, completeness %.3f; read as zed: mean %.2f mm, "
              "completeness %.3f, %s out-of-range confidence pixels\n",
              1e3 * against_stereo.mean, against_stereo.completeness, 1e3 * wrong_against_stereo.mean,
              wrong_against_stereo.completeness, wrong["depth_input"]["out_of_range_confidence_pixels"].dump().c_str());
  EXPECT_LT(against_stereo.mean, 0.005);
  EXPECT_GT(against_stereo.completeness, 0.9);
  EXPECT_GT(wrong_against_stereo.mean, against_stereo.mean + 1e-3);  // the weights moved the surface
}

}  // namespace
}  // namespace confmap::ros1
