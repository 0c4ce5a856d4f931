#include "confmap/io/tum.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("confmap_tum_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "depth");
  return dir;
}

std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TumTrajectory, ParsesPosesAsCameraToWorld) {
  const fs::path dir = TempDir("traj");
  const std::string path = (dir / "traj.txt").string();
  // 90° about z: camera x axis maps to world y.
  std::ofstream(path) << "# comment\n1.5 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n";
  const auto poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_DOUBLE_EQ(poses[0].time, 1.5);
  const Eigen::Vector3d p = poses[0].T_world_frame * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 1.0, 1e-9);
  EXPECT_NEAR(p.y(), 3.0, 1e-9);
  EXPECT_NEAR(p.z(), 3.0, 1e-9);
  WriteTumTrajectory((dir / "back.txt").string(), poses);
  const auto back = ReadTumTrajectory((dir / "back.txt").string());
  EXPECT_TRUE(back[0].T_world_frame.isApprox(poses[0].T_world_frame, 1e-8));
}

TEST(TumTrajectory, BadLinesNameFileAndLine) {
  const fs::path dir = TempDir("bad");
  const std::string path = (dir / "traj.txt").string();
  std::ofstream(path) << "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0.5 0.5\n";
  EXPECT_EQ(ErrorOf([&] { ReadTumTrajectory(path); }), path + ":2: quaternion is not of unit length (norm 0.707107)");
  std::ofstream(path) << "0 0 0 x 0 0 0 1\n";
  EXPECT_NE(ErrorOf([&] { ReadTumTrajectory(path); }).find(path + ":1: expected"), std::string::npos);
  std::ofstream(path) << "0 0 0 nan 0 0 0 1\n";
  EXPECT_NE(ErrorOf([&] { ReadTumTrajectory(path); }).find("not finite"), std::string::npos);
}

TEST(TumRgbd, AssociatesDepthWithNearestPoseWithin20ms) {
  const fs::path dir = TempDir("seq");
  std::ofstream(dir / "depth.txt") << "# depth\n1.000 depth/a.png\n2.000 depth/b.png\n3.000 depth/c.png\n";
  std::ofstream(dir / "groundtruth.txt") << "0.990 0 0 0 0 0 0 1\n1.015 1 0 0 0 0 0 1\n2.030 2 0 0 0 0 0 1\n3.010 3 0 0 0 0 0 1\n";
  int skipped = 0;
  const auto frames = ReadTumRgbd(dir.string(), 0.02, &skipped);
  ASSERT_EQ(frames.size(), 2u);  // 2.000 has no pose within 20 ms
  EXPECT_EQ(skipped, 1);
  EXPECT_DOUBLE_EQ(frames[0].T_world_cam.translation().x(), 0.0);  // 0.990 is nearer than 1.015
  EXPECT_DOUBLE_EQ(frames[1].T_world_cam.translation().x(), 3.0);
  EXPECT_EQ(frames[1].depth_path, (dir / "depth/c.png").string());
  EXPECT_TRUE(frames[0].intensity_path.empty());
}

TEST(TumRgbd, DepthPngIsScaledAndSizeChecked) {
  const fs::path dir = TempDir("png");
  cv::Mat raw(4, 6, CV_16U, cv::Scalar(10000));
  const std::string path = (dir / "d.png").string();
  cv::imwrite(path, raw);
  const cv::Mat depth = ReadDepthPng(path, 5000.0, 6, 4);
  EXPECT_FLOAT_EQ(depth.at<float>(2, 3), 2.0f);
  EXPECT_EQ(ErrorOf([&] { ReadDepthPng(path, 5000.0, 640, 480); }), path + ": image is 6x4, expected 640x480");
  EXPECT_NE(ErrorOf([&] { ReadDepthPng((dir / "none.png").string(), 5000.0, 6, 4); }).find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace confmap
