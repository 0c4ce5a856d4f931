#include "confmap/sim/scene.h"

#include <gtest/gtest.h>

namespace confmap::sim {
namespace {

TEST(Scene, SphereRayAndDistanceAgree) {
  Scene scene;
  scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(0, 0, 5), 1.0));
  auto hit = scene.Raycast(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.0, 1e-12);
  EXPECT_NEAR(scene.SignedDistance(Eigen::Vector3d(0, 0, 5)), -1.0, 1e-12);
  EXPECT_NEAR(scene.SignedDistance(Eigen::Vector3d(0, 3, 5)), 2.0, 1e-12);
}

TEST(Scene, RoomIsHitFromInsideAndSolidOutside) {
  Box room(Eigen::Vector3d(-2, -2, -1), Eigen::Vector3d(2, 2, 1), /*inside_out=*/true);
  auto hit = room.Intersect(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 2.0, 1e-12);
  EXPECT_NEAR(hit->normal.x(), -1.0, 1e-12);
  EXPECT_NEAR(room.SignedDistance(Eigen::Vector3d(1.5, 0, 0)), 0.5, 1e-12);
  EXPECT_NEAR(room.SignedDistance(Eigen::Vector3d(3, 0, 0)), -1.0, 1e-12);
}

TEST(Scene, RenderedDepthOfAFrontoParallelPlaneIsConstant) {
  Scene scene;
  scene.Add(std::make_shared<Plane>(Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(0, 0, -1)));
  PinholeCamera cam{100, 100, 31.5, 23.5, 64, 48};
  const cv::Mat depth = RenderDepth(scene, cam, Transform::Identity());
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) ASSERT_NEAR(depth.at<float>(v, u), 3.0f, 1e-5f);
}

}  // namespace
}  // namespace confmap::sim
