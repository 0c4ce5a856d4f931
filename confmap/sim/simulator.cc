#include "confmap/sim/simulator.h"

#include <cmath>

#include "confmap/core/error.h"

namespace confmap {
const std::vector<std::pair<sim::SceneKind, std::string>>& EnumNames<sim::SceneKind>::Get() {
  static const std::vector<std::pair<sim::SceneKind, std::string>> names{{sim::SceneKind::kTank, "tank"},
                                                                         {sim::SceneKind::kFjord, "fjord"}};
  return names;
}
const std::vector<std::pair<sim::DatasetFormat, std::string>>& EnumNames<sim::DatasetFormat>::Get() {
  static const std::vector<std::pair<sim::DatasetFormat, std::string>> names{{sim::DatasetFormat::kEuroc, "euroc"},
                                                                             {sim::DatasetFormat::kTum, "tum"},
                                                                             {sim::DatasetFormat::kRosbag, "rosbag"}};
  return names;
}
}  // namespace confmap

namespace confmap::sim {

void Validate(const SimulatorOptions& o) {
  if (o.seed < 0) Fail("seed: expected a number >= 0, got {}", o.seed);
  if (!(o.mesh_resolution >= 0.005 && o.mesh_resolution <= 10))
    Fail("mesh_resolution: expected 0.005 to 10 metres, got {}", o.mesh_resolution);
  if (!(o.visible_range > 0 && o.visible_range <= 1000))
    Fail("visible_range: expected 0 to 1000 metres, got {}", o.visible_range);
  Validate(o.camera, "camera");
  Validate(o.image, "image");
  Validate(o.trajectory, "trajectory");
  if (o.scene == SceneKind::kTank) Validate(o.tank, "tank");
  else Validate(o.fjord, "fjord");
  Validate(o.depth_sensor, "depth_sensor");
  if (o.depth_sensor.enabled && !o.depth_sensor.Registered() && o.format != DatasetFormat::kRosbag)
    Fail("depth_sensor.offset_x/y/z, tilt_deg: only a rosbag holds a depth camera apart from the left one; "
         "the {} layout's depth is the left camera's", EnumToString(o.format));
}

StereoFrame Simulation::Render(std::size_t k) const {
  if (k >= poses.size()) Fail("simulation: frame {} of {}", k, poses.size());
  return RenderStereo(world.scene, rig, poses[k].T_world_cam, image, Hash64(seed * 0x100000001b3ULL + k));
}

Transform Simulation::T_left_depth() const {
  Transform T = Transform::Identity();
  T.linear() = Eigen::AngleAxisd(depth_sensor.tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(depth_sensor.offset_x, depth_sensor.offset_y, depth_sensor.offset_z);
  return T;
}

SensorDepth Simulation::SenseDepth(std::size_t k, const StereoFrame& frame) const {
  const double focal_times_baseline = rig.camera.fx * rig.baseline;
  const uint64_t noise_seed = Hash64(seed * 0x100000001b3ULL + k) ^ 0x64657074680aULL;
  if (depth_sensor.Registered()) return sim::SenseDepth(frame.depth, focal_times_baseline, depth_sensor, noise_seed);
  const Transform T_world_left = poses.at(k).T_world_cam;
  Transform T_left_light = Transform::Identity();
  T_left_light.translation() = Eigen::Vector3d(image.light_x, image.light_y, image.light_z);
  cv::Mat depth;
  RenderImage(world.scene, rig.camera, T_world_left * T_left_depth(), T_world_left * T_left_light, image, noise_seed, &depth);
  return sim::SenseDepth(depth, focal_times_baseline, depth_sensor, noise_seed);
}

Simulation MakeSimulation(const SimulatorOptions& o) {
  Validate(o);
  Simulation sim;
  sim.seed = static_cast<uint64_t>(o.seed);
  sim.world = o.scene == SceneKind::kTank ? MakeTank(o.tank, sim.seed) : MakeFjord(o.fjord, sim.seed);
  sim.rig = MakeRig(o.camera);
  sim.poses = MakeTrajectory(sim.world, o.tank, o.fjord, o.trajectory, o.camera.rate_hz);
  sim.image = o.image;
  sim.depth_sensor = o.depth_sensor;
  return sim;
}

}  // namespace confmap::sim
