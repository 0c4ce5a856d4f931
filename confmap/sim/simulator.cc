#include "confmap/sim/simulator.h"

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
}

StereoFrame Simulation::Render(std::size_t k) const {
  if (k >= poses.size()) Fail("simulation: frame {} of {}", k, poses.size());
  return RenderStereo(world.scene, rig, poses[k].T_world_cam, image, Hash64(seed * 0x100000001b3ULL + k));
}

Simulation MakeSimulation(const SimulatorOptions& o) {
  Validate(o);
  Simulation sim;
  sim.seed = static_cast<uint64_t>(o.seed);
  sim.world = o.scene == SceneKind::kTank ? MakeTank(o.tank, sim.seed) : MakeFjord(o.fjord, sim.seed);
  sim.rig = MakeRig(o.camera);
  sim.poses = MakeTrajectory(sim.world, o.tank, o.fjord, o.trajectory, o.camera.rate_hz);
  sim.image = o.image;
  return sim;
}

}  // namespace confmap::sim
