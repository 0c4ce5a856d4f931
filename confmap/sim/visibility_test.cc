#include "confmap/sim/visibility.h"

#include <gtest/gtest.h>

#include "confmap/sim/render.h"
#include "confmap/sim/scene.h"
#include "confmap/sim/trajectory.h"

namespace confmap::sim {
namespace {

TEST(Visibility, OnlyFacesInViewUnoccludedAndInRangeAreSeen) {
  // A room with a box on the floor; the camera looks along +x at the box and the far wall.
  Scene scene;
  scene.Add(std::make_shared<Box>(Eigen::Vector3d(-5, -3, 0), Eigen::Vector3d(5, 3, 2), true));
  scene.Add(std::make_shared<Box>(Eigen::Vector3d(1, -0.5, -0.01), Eigen::Vector3d(2, 0.5, 1.0)));
  const Mesh mesh = GroundTruthMesh(scene, 0.1);
  CameraOptions options;
  options.width = 160;
  options.height = 120;
  const PinholeCamera camera = MakeRig(options).camera;
  const Transform pose = LookPose({-2, 0, 0.6}, 0.0, 0.0);
  const cv::Mat depth = RenderDepth(scene, camera, pose);
  VisibilityMarker marker(mesh);
  marker.Add(depth, camera, pose, 100);
  const Mesh seen = marker.Seen();
  ASSERT_GT(seen.triangles.size(), 100u);
  EXPECT_EQ(marker.seen_faces(), seen.triangles.size());
  const Transform T_cam_world = pose.inverse();
  for (const auto& t : seen.triangles) {
    const Eigen::Vector3d c = (seen.vertices[t[0]] + seen.vertices[t[1]] + seen.vertices[t[2]]).cast<double>() / 3;
    ASSERT_GT((T_cam_world * c).z(), 0);                                          // nothing behind the camera
    ASSERT_FALSE(c.x() > 4.99 && std::abs(c.y()) < 0.3 && c.z() < 0.9);          // far wall behind the box
    ASSERT_FALSE(c.x() < -4.99);                                                  // the wall behind
  }
  // A short range keeps only the box's front face and the floor near the camera.
  VisibilityMarker near(mesh);
  near.Add(depth, camera, pose, 3.0);
  EXPECT_LT(near.seen_faces(), marker.seen_faces() / 2);
  EXPECT_GT(near.seen_faces(), 0u);
}

}  // namespace
}  // namespace confmap::sim
