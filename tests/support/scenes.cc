#include "tests/support/scenes.h"

#include <cmath>

namespace confmap::testing {

PinholeCamera SmallCamera(int width, int height) {
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 0.75 * width;
  cam.cx = 0.5 * width - 0.5;
  cam.cy = 0.5 * height - 0.5;
  return cam;
}

Transform LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(z.dot(up)) > 0.99) up = Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d x = z.cross(up).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                // image down
  Transform T = Transform::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

std::vector<Transform> OrbitPoses(const Eigen::Vector3d& center, double radius, double height, int count) {
  std::vector<Transform> poses;
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * M_PI * i / count;
    poses.push_back(LookAt(center + Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), height), center));
  }
  return poses;
}

DepthFrame RenderFrame(const sim::Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam, double max_depth) {
  DepthFrame frame;
  frame.camera = camera;
  frame.T_world_cam = T_world_cam;
  frame.depth = sim::RenderDepth(scene, camera, T_world_cam, max_depth);
  return frame;
}

sim::Scene SphereScene(const Eigen::Vector3d& center, double radius) {
  sim::Scene scene;
  scene.Add(std::make_shared<sim::Sphere>(center, radius));
  return scene;
}

std::vector<Transform> SpherePoses() {
  std::vector<Transform> poses = OrbitPoses(Eigen::Vector3d::Zero(), 2.6, 0.8, 8);
  for (const auto& p : OrbitPoses(Eigen::Vector3d::Zero(), 2.0, -1.6, 4)) poses.push_back(p);
  poses.push_back(LookAt(Eigen::Vector3d(0.05, 0.02, 2.8), Eigen::Vector3d::Zero()));
  poses.push_back(LookAt(Eigen::Vector3d(-0.04, 0.03, -2.8), Eigen::Vector3d::Zero()));
  return poses;
}

sim::Scene GroundPlaneScene() {
  sim::Scene scene;
  scene.Add(std::make_shared<sim::Plane>(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1)));
  return scene;
}

sim::Scene RoomScene(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& ball, double ball_radius) {
  sim::Scene scene;
  scene.Add(std::make_shared<sim::Box>(lo, hi, /*inside_out=*/true));
  scene.Add(std::make_shared<sim::Sphere>(ball, ball_radius));
  return scene;
}

TsdfOptions AnalyticTsdfOptions(float voxel, IntegratorKind kind, DistanceModel distance) {
  TsdfOptions o;
  o.voxel_size = voxel;
  o.voxels_per_side = 8;
  o.truncation = 4 * voxel;
  o.integrator = kind;
  o.distance = distance;
  o.weighting = Weighting::kConstant;
  o.weight_update = WeightUpdate::kAccumulate;
  return o;
}

}  // namespace confmap::testing
