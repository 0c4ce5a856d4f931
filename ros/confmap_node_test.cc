// confmap_node end to end: a private rosmaster on a free loopback port, the node, and a short
// simulated tank sequence published with TF poses, as a driver and a VIO would. The mesh, surface
// voxels, ESDF slice and depth must arrive with sane content; everything is stopped afterwards,
// failure or not.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <cmath>
#include <thread>

#include <cv_bridge/cv_bridge.h>
#include <nav_msgs/GetPlan.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>
#include <std_srvs/Trigger.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_msgs/TFMessage.h>

#include "confmap/io/map_file.h"
#include "confmap/sim/simulator.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/io/ply.h"
#include "ros/bag_run.h"
#include "ros/messages.h"
#include "tests/support/cli.h"

namespace confmap::ros1 {
namespace {

int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t length = sizeof(address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

// A child process, interrupted (then killed) when this goes out of scope.
class Child {
 public:
  Child(std::vector<std::string> argv, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      freopen(log.c_str(), "w", stdout);
      dup2(fileno(stdout), fileno(stderr));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Child() { Stop(); }
  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGINT);
    for (int i = 0; i < 50; ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

template <class Done>
bool WaitFor(Done done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done();
}

// A private rosmaster on a free loopback port, with this process as a ROS node; roscpp is
// initialised once a process, so the suites below run in processes of their own (one test each,
// gtest_discover_tests' default).
void StartMaster(const std::string& dir, std::unique_ptr<Child>& master) {
  const int port = FreeLoopbackPort();
  setenv("ROS_MASTER_URI", ("http://127.0.0.1:" + std::to_string(port)).c_str(), 1);
  setenv("ROS_IP", "127.0.0.1", 1);
  setenv("ROS_HOME", dir.c_str(), 1);
  setenv("ROS_LOG_DIR", dir.c_str(), 1);
  master = std::make_unique<Child>(std::vector<std::string>{CONFMAP_ROSMASTER, "--core", "-p", std::to_string(port)},
                                   dir + "/master.log");
  int argc = 1;
  char name[] = "confmap_node_test";
  char* argv[] = {name, nullptr};
  ::ros::init(argc, argv, "confmap_node_test", ::ros::init_options::NoSigintHandler | ::ros::init_options::AnonymousName);
  ASSERT_TRUE(WaitFor([] { return ::ros::master::check(); }, 20.0)) << testing::ReadFile(dir + "/master.log");
}

TEST(ConfmapNode, PublishesMeshVoxelsEsdfSliceAndDepthFromASimulatedSequence) {
  const std::string dir = testing::FreshTempDir("node");
  std::unique_ptr<Child> master;
  ASSERT_NO_FATAL_FAILURE(StartMaster(dir, master));
  ::ros::AsyncSpinner spinner(2);
  spinner.start();
  ::ros::NodeHandle nh;
  ::ros::param::set("/confmap_node/publish_period", 0.5);
  ::ros::param::set("/confmap_node/mapper/threads", 2);
  ::ros::param::set("/confmap_node/mapper/esdf/enabled", true);
  ::ros::param::set("/confmap_node/output_dir", dir);

  std::mutex mutex;
  visualization_msgs::Marker mesh;
  sensor_msgs::PointCloud2 voxels, slice;
  sensor_msgs::Image depth;
  auto keep = [&mutex](auto& slot) {
    return [&mutex, &slot](const auto& message) {
      std::lock_guard<std::mutex> lock(mutex);
      slot = *message;
    };
  };
  const auto mesh_sub = nh.subscribe<visualization_msgs::Marker>("/confmap_node/mesh", 1, keep(mesh));
  const auto voxels_sub = nh.subscribe<sensor_msgs::PointCloud2>("/confmap_node/surface_voxels", 1, keep(voxels));
  const auto slice_sub = nh.subscribe<sensor_msgs::PointCloud2>("/confmap_node/esdf_slice", 1, keep(slice));
  const auto depth_sub = nh.subscribe<sensor_msgs::Image>("/confmap_node/depth", 1, keep(depth));
  auto left_pub = nh.advertise<sensor_msgs::Image>("/left/image_raw", 4);
  auto right_pub = nh.advertise<sensor_msgs::Image>("/right/image_raw", 4);
  auto left_info_pub = nh.advertise<sensor_msgs::CameraInfo>("/left/camera_info", 4, true);
  auto right_info_pub = nh.advertise<sensor_msgs::CameraInfo>("/right/camera_info", 4, true);
  auto tf_pub = nh.advertise<tf2_msgs::TFMessage>("/tf", 16);

  Child node({CONFMAP_NODE_BINARY}, dir + "/node.log");
  ASSERT_TRUE(WaitFor([&] { return left_pub.getNumSubscribers() > 0 && right_pub.getNumSubscribers() > 0; }, 30.0))
      << testing::ReadFile(dir + "/node.log");

  sim::SimulatorOptions so;
  so.camera.width = 320;
  so.camera.height = 240;
  so.trajectory.frames = 150;
  const sim::Simulation sim = sim::MakeSimulation(so);
  constexpr int kFrames = 12;
  for (int k = 0; k < kFrames; ++k) {
    const sim::StereoFrame frame = sim.Render(k);
    std_msgs::Header header;
    header.stamp = ::ros::Time::now();
    header.frame_id = "left_camera_optical";
    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped t;
    t.header = header;
    t.header.frame_id = "world";
    t.child_frame_id = "left_camera_optical";
    t.transform = ToTransform(sim.poses[k].T_world_cam);
    tf.transforms.push_back(t);
    tf_pub.publish(tf);
    for (bool right : {false, true}) {
      sensor_msgs::CameraInfo info = RectifiedCameraInfo(sim.rig.camera, sim.rig.baseline, right, header.frame_id);
      info.header.stamp = header.stamp;
      (right ? right_info_pub : left_info_pub).publish(info);
    }
    // One frame at a time: the next goes out once the node has published this one's depth, so it
    // fuses every frame (it drops the older of two waiting pairs) whatever the machine's speed. A
    // pair sent before the node has its camera_info is sent again.
    bool fused = false;
    for (int attempt = 0; attempt < 6 && !fused; ++attempt) {
      left_pub.publish(cv_bridge::CvImage(header, "mono8", frame.left).toImageMsg());
      right_pub.publish(cv_bridge::CvImage(header, "mono8", frame.right).toImageMsg());
      fused = WaitFor(
          [&] {
            std::lock_guard<std::mutex> lock(mutex);
            return depth.header.stamp == header.stamp;
          },
          5.0);
    }
    ASSERT_TRUE(fused) << "frame " << k << " was never fused\n" << testing::ReadFile(dir + "/node.log");
  }
  const bool arrived = WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return mesh.points.size() > 3 * 500 && voxels.width > 200 && slice.width > 50 && depth.width > 0;
      },
      30.0);
  // The map as a file, through the service.
  std_srvs::Trigger save;
  const bool saved = ::ros::service::call("/confmap_node/save_map", save);
  node.Stop();
  const std::string log = testing::ReadFile(dir + "/node.log");
  ASSERT_TRUE(arrived) << "mesh points " << mesh.points.size() << ", voxels " << voxels.width << ", slice " << slice.width
                       << ", depth " << depth.width << "\n" << log;
  std::lock_guard<std::mutex> lock(mutex);

  EXPECT_EQ(mesh.type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(mesh.header.frame_id, "world");
  EXPECT_EQ(mesh.points.size() % 3, 0u);
  EXPECT_EQ(mesh.colors.size(), mesh.points.size());
  // The tank is 40 × 6.45 × 1.5 m with its floor at z = 0: the mesh lies inside it.
  for (const auto& p : mesh.points) {
    ASSERT_GT(p.z, -0.2);
    ASSERT_LT(p.z, 1.7);
    ASSERT_GT(p.y, -0.2);
    ASSERT_LT(p.y, 6.65);
  }
  std::size_t confident = 0;
  for (sensor_msgs::PointCloud2ConstIterator<float> c(voxels, "confidence"); c != c.end(); ++c) {
    ASSERT_GE(*c, 0.0f);
    ASSERT_LE(*c, 1.0f);
    confident += *c > 0.5f;
  }
  EXPECT_GT(confident, 0u);
  // Each voxel also carries its distance spread and how many frames it fused.
  std::size_t seen_often = 0;
  sensor_msgs::PointCloud2ConstIterator<float> spread(voxels, "distance_std");
  for (sensor_msgs::PointCloud2ConstIterator<float> n(voxels, "observations"); n != n.end(); ++n, ++spread) {
    ASSERT_GE(*n, 1.0f);
    ASSERT_GE(*spread, 0.0f);  // never NaN: this map kept its statistics from the first frame
    ASSERT_LT(*spread, 0.5f);
    seen_often += *n >= 3.0f;
  }
  EXPECT_GT(seen_often, 0u);
  // The slice (z = the ESDF slice height) crosses the tank wall: distances from a voxel near it up
  // into the open water, all within ±max_distance.
  float nearest = 1e9f, farthest = 0.0f;
  for (sensor_msgs::PointCloud2ConstIterator<float> d(slice, "distance"); d != d.end(); ++d) {
    ASSERT_TRUE(std::isfinite(*d));
    ASSERT_LE(std::abs(*d), 2.0f + 1e-3f);
    nearest = std::min(nearest, std::abs(*d));
    farthest = std::max(farthest, *d);
  }
  EXPECT_LT(nearest, 0.1f);
  EXPECT_GT(farthest, 0.3f);
  ASSERT_TRUE(saved && save.response.success) << save.response.message;
  const LoadedMap saved_map = LoadMap(save.response.message);
  EXPECT_GT(saved_map.tsdf.size(), 50u);
  EXPECT_EQ(saved_map.info.frames, kFrames);  // each frame fused once, none dropped
  EXPECT_EQ(depth.encoding, "32FC1");
  EXPECT_EQ(depth.width, 320u);
  EXPECT_NE(log.find("frames fused, "), std::string::npos) << "the closing figures\n" << log;
  spinner.stop();
  ::ros::shutdown();
}

// Depth mode on the simulator's depth bag (depth, camera_info, confidence and odometry, as a ZED
// and a VIO would send them), played by `rosbag play` through the master: the node pairs each
// depth image with its confidence by stamp, places it by odometry and publishes surface voxels
// with a confidence field, inside the tank. The stand-in (for depth without confidence) is never
// needed: every frame had its confidence. Then ~plan_next_view plans the next view in that map.
TEST(ConfmapNode, DepthModeMapsASimulatedDepthBagPlayedThroughTheMasterAndPlansTheNextView) {
  const std::string dir = testing::FreshTempDir("node_depth");
  sim::SimulatorOptions so;
  so.camera.width = 320;
  so.camera.height = 240;
  so.trajectory.frames = 30;
  so.mesh_resolution = 0.2;
  so.depth_sensor.enabled = true;
  const std::string bag = WriteSimulationBag(sim::MakeSimulation(so), so, dir).root;

  std::unique_ptr<Child> master;
  ASSERT_NO_FATAL_FAILURE(StartMaster(dir, master));
  ::ros::AsyncSpinner spinner(2);
  spinner.start();
  ::ros::NodeHandle nh;
  ::ros::param::set("/confmap_node/input", std::string("depth"));
  ::ros::param::set("/confmap_node/mapper/esdf/enabled", true);
  ::ros::param::set("/confmap_node/pose_source", std::string("odom"));
  ::ros::param::set("/confmap_node/publish_period", 0.5);
  ::ros::param::set("/confmap_node/mapper/threads", 2);
  std::mutex mutex;
  sensor_msgs::PointCloud2 voxels;
  std::size_t depth_out = 0;
  const auto voxels_sub = nh.subscribe<sensor_msgs::PointCloud2>("/confmap_node/surface_voxels", 1,
                                                                [&](const sensor_msgs::PointCloud2ConstPtr& m) {
                                                                  std::lock_guard<std::mutex> lock(mutex);
                                                                  voxels = *m;
                                                                });
  const auto depth_sub = nh.subscribe<sensor_msgs::Image>("/confmap_node/depth", 8, [&](const sensor_msgs::ImageConstPtr&) {
    std::lock_guard<std::mutex> lock(mutex);
    ++depth_out;
  });
  visualization_msgs::MarkerArray candidates;
  const auto candidates_sub = nh.subscribe<visualization_msgs::MarkerArray>(
      "/confmap_node/view_candidates", 1, [&](const visualization_msgs::MarkerArrayConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        candidates = *m;
      });
  Child node({CONFMAP_NODE_BINARY, "depth/image:=/depth/image", "depth/camera_info:=/depth/camera_info",
              "confidence/image:=/confidence/image", "odom:=/odom"},
             dir + "/node.log");
  // Played once the node listens (a stand-in publisher sees its subscription), at half speed.
  {
    auto probe = nh.advertise<sensor_msgs::Image>("/depth/image", 1);
    ASSERT_TRUE(WaitFor([&] { return probe.getNumSubscribers() > 0; }, 30.0)) << testing::ReadFile(dir + "/node.log");
  }
  Child player({"/usr/bin/rosbag", "play", "--quiet", "-r", "0.5", bag}, dir + "/play.log");
  const bool arrived = WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return voxels.width >= 1000 && depth_out >= 20;
      },
      120.0);
  player.Stop();
  // The next view from the last camera: a path through the map's free space, clear of the true
  // walls (the ground-truth mesh beside the bag, which the node never saw), and the candidates.
  nav_msgs::GetPlan plan;
  const bool planned = arrived && ::ros::service::call("/confmap_node/plan_next_view", plan);
  const bool marked = WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return candidates.markers.size() > 2;
      },
      10.0);
  node.Stop();
  const std::string log = testing::ReadFile(dir + "/node.log");
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_TRUE(arrived) << "voxels " << voxels.width << ", depth frames out " << depth_out << "\n"
                       << log << testing::ReadFile(dir + "/play.log");
  ASSERT_TRUE(planned) << log;
  ASSERT_GE(plan.response.plan.poses.size(), 2u) << log;
  EXPECT_EQ(plan.response.plan.header.frame_id, "world");
  const Mesh truth = ReadPlyMesh(dir + "/ground_truth_mesh.ply");
  const MeshDistance to_truth(truth, 1.0);
  for (const auto& waypoint : plan.response.plan.poses) {
    const auto& q = waypoint.pose.position;
    EXPECT_GT(to_truth.Distance(Eigen::Vector3f(q.x, q.y, q.z)), 0.25) << q.x << " " << q.y << " " << q.z;
  }
  EXPECT_TRUE(marked) << "no candidate markers\n" << log;
  EXPECT_NE(log.find("next view at"), std::string::npos) << log;
  std::size_t confident = 0;
  for (sensor_msgs::PointCloud2ConstIterator<float> c(voxels, "confidence"); c != c.end(); ++c) {
    ASSERT_GE(*c, 0.0f);
    ASSERT_LE(*c, 1.0f);
    confident += *c > 0.2f;
  }
  EXPECT_GT(confident, 100u) << "of " << voxels.width;
  std::printf("depth mode: %u surface voxels, %zu above confidence 0.2, %zu depth frames fused and published\n",
              voxels.width, confident, depth_out);
  for (sensor_msgs::PointCloud2ConstIterator<float> p(voxels, "x"); p != p.end(); ++p) {
    ASSERT_GT(p[2], -0.2f);  // the tank: floor at z = 0, 1.5 m deep, 6.45 m wide
    ASSERT_LT(p[2], 1.7f);
    ASSERT_GT(p[1], -0.2f);
    ASSERT_LT(p[1], 6.65f);
  }
  EXPECT_EQ(log.find("no confidence/image"), std::string::npos) << log;
  EXPECT_NE(log.find("frames fused, "), std::string::npos) << log;
  spinner.stop();
  ::ros::shutdown();
}

}  // namespace
}  // namespace confmap::ros1
