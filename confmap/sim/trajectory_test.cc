#include "confmap/sim/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "confmap/sim/render.h"

namespace confmap::sim {
namespace {

double ValidShare(const cv::Mat& depth) { return cv::countNonZero(depth > 0) / static_cast<double>(depth.total()); }

TEST(Trajectory, LookPoseIsARotationWithTheCameraAxesOfTheConvention) {
  const Transform T = LookPose({1, 2, 3}, 0.3, 16 * M_PI / 180);
  EXPECT_NEAR((T.rotation().transpose() * T.rotation() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(T.rotation().determinant(), 1, 1e-12);
  const Eigen::Vector3d forward = T.rotation().col(2), down = T.rotation().col(1), right = T.rotation().col(0);
  EXPECT_NEAR(std::asin(-forward.z()) * 180 / M_PI, 16, 1e-9);  // tilted down
  EXPECT_NEAR(std::atan2(forward.y(), forward.x()), 0.3, 1e-12);
  EXPECT_LT(down.z(), 0);                // image y points down in the world
  EXPECT_NEAR(right.z(), 0, 1e-12);      // no roll
}

TEST(Trajectory, TankLapsCloseAndStayInsideTheWaterTiltedDown16Degrees) {
  const TankOptions tank;
  const TrajectoryOptions o;
  const auto one = TankLaps(tank, o.tank, 1, 150, 10, o.start_ns);
  const auto two = TankLaps(tank, o.tank, 2, 300, 10, o.start_ns);
  ASSERT_EQ(one.size(), 150u);
  ASSERT_EQ(two.size(), 300u);
  double path = 0;
  for (std::size_t k = 0; k < one.size(); ++k) {
    const Eigen::Vector3d p = one[k].T_world_cam.translation();
    EXPECT_NEAR(p.z(), 0.9, 1e-12);
    EXPECT_TRUE(p.x() >= 1.5 - 1e-9 && p.x() <= 38.5 + 1e-9 && p.y() >= 1.5 - 1e-9 && p.y() <= 4.95 + 1e-9);
    EXPECT_NEAR(std::asin(-one[k].T_world_cam.rotation()(2, 2)) * 180 / M_PI, 16, 1e-9);
    EXPECT_EQ(one[k].stamp_ns, 1000000000 + static_cast<int64_t>(k) * 100000000);
    // The second lap retraces the first.
    EXPECT_NEAR((two[k + 150].T_world_cam.translation() - p).norm(), 0, 1e-9);
    if (k > 0) path += (p - one[k - 1].T_world_cam.translation()).norm();
  }
  path += (one.front().T_world_cam.translation() - one.back().T_world_cam.translation()).norm();
  // A 37 × 3.45 m rectangle with 1 m corner arcs: 2·(35 + 1.45) + 2π; chords cut the arcs a little.
  EXPECT_NEAR(path, 2 * (35 + 1.45) + 2 * M_PI, 0.1);
}

TEST(Trajectory, EveryTankFrameSeesTheTankAndTheLapSeesEveryRegion) {
  const World tank = MakeTank(TankOptions{}, 1);
  CameraOptions camera;
  camera.width = 90;  // an eighth of the resolution: the same view, 64 times fewer rays
  camera.height = 68;
  const CameraRig rig = MakeRig(camera);
  const auto poses = MakeTrajectory(tank, TankOptions{}, FjordOptions{}, TrajectoryOptions{}, 10);
  ASSERT_EQ(poses.size(), 150u);
  std::set<int> seen;
  int sees_patch = 0;
  for (const auto& pose : poses) {
    const cv::Mat depth = RenderDepth(tank.scene, rig.camera, pose.T_world_cam);
    const double valid = ValidShare(depth);
    EXPECT_GT(valid, 0.6);
    cv::Scalar mean = cv::mean(depth, depth > 0);
    EXPECT_GT(mean[0], 0.5);
    EXPECT_LT(mean[0], 8.0);  // looking at the near wall and floor, not down the tank
    const cv::Mat regions = RenderRegions(tank.scene, rig.camera, pose.T_world_cam);
    for (int r = 0; r < kRegionCount; ++r)
      if (cv::countNonZero(regions == r) > 0) seen.insert(r);
    if (cv::countNonZero(regions == static_cast<int>(Region::kTexturePoor)) > 0.1 * regions.total()) ++sees_patch;
  }
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kFloor)));
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kWall)));
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kObject)));
  EXPECT_GE(sees_patch, 5);  // the patch fills a tenth of the picture in several frames
}

TEST(Trajectory, EveryFjordFrameSeesTheSeabed) {
  const World fjord = MakeFjord(FjordOptions{}, 1);
  CameraOptions camera;
  camera.width = 90;
  camera.height = 68;
  const CameraRig rig = MakeRig(camera);
  const auto poses = MakeTrajectory(fjord, TankOptions{}, FjordOptions{}, TrajectoryOptions{}, 10);
  ASSERT_EQ(poses.size(), 150u);
  std::set<int> seen;
  for (const auto& pose : poses) {
    EXPECT_LT(pose.T_world_cam.translation().z(), 0);  // under water
    const cv::Mat depth = RenderDepth(fjord.scene, rig.camera, pose.T_world_cam);
    EXPECT_GT(ValidShare(depth), 0.7);
    const cv::Mat regions = RenderRegions(fjord.scene, rig.camera, pose.T_world_cam);
    for (int r = 0; r < kRegionCount; ++r)
      if (cv::countNonZero(regions == r) > 0) seen.insert(r);
  }
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kSeabed)));
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kPillar)));
  EXPECT_TRUE(seen.count(static_cast<int>(Region::kRock)));
}

TEST(Trajectory, BadOptionsNameTheOption) {
  TrajectoryOptions o;
  o.laps = 0;
  try {
    Validate(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.laps"), std::string::npos) << e.what();
  }
  TankLapOptions lap;
  lap.height = 2.0;
  EXPECT_THROW(TankLaps(TankOptions{}, lap, 1, 10, 10, 0), Error);
}

}  // namespace
}  // namespace confmap::sim
