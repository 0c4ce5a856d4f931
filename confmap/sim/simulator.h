// The simulator as one thing to configure and run: which world, camera, water and trajectory, and
// the frames they give. Owns: SimulatorOptions (every knob, with defaults, loadable from YAML) and
// Simulation (world + rig + poses → a rendered frame on request). Does not own: the worlds, the
// image formation or the paths themselves (worlds.h, render.h, trajectory.h), files (dataset.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/sim/depth_sensor.h"
#include "confmap/sim/render.h"
#include "confmap/sim/trajectory.h"
#include "confmap/sim/worlds.h"

namespace confmap::sim {

enum class SceneKind { kTank, kFjord };
enum class DatasetFormat { kEuroc, kTum, kRosbag };

}  // namespace confmap::sim

namespace confmap {
template <>
struct EnumNames<sim::SceneKind> {
  static const std::vector<std::pair<sim::SceneKind, std::string>>& Get();
};
template <>
struct EnumNames<sim::DatasetFormat> {
  static const std::vector<std::pair<sim::DatasetFormat, std::string>>& Get();
};
}  // namespace confmap

namespace confmap::sim {

struct SimulatorOptions {
  SceneKind scene = SceneKind::kTank;            // tank | fjord
  int64_t seed = 1;                              // textures, rocks and sensor noise; same seed, same files
  DatasetFormat format = DatasetFormat::kEuroc;  // euroc | tum | rosbag (ROS builds): the layout `confmap simulate` writes
  double mesh_resolution = 0.1;                  // metres: edge length of the ground-truth mesh's flat faces
  double visible_range = 6.0;                    // metres: faces seen nearer than this make the visible mesh
  TankOptions tank;
  FjordOptions fjord;
  CameraOptions camera;
  ImageOptions image;
  TrajectoryOptions trajectory;
  DepthSensorOptions depth_sensor;  // a depth camera beside the stereo pair (--with-depth)
};

template <class V>
void VisitFields(V& v, SimulatorOptions& o) {
  v("scene", o.scene);
  v("seed", o.seed);
  v("format", o.format);
  v("mesh_resolution", o.mesh_resolution);
  v("visible_range", o.visible_range);
  v("tank", o.tank);
  v("fjord", o.fjord);
  v("camera", o.camera);
  v("image", o.image);
  v("trajectory", o.trajectory);
  v("depth_sensor", o.depth_sensor);
}

// Throws confmap::Error naming the option's path (e.g. "image.turbidity") and what was expected.
void Validate(const SimulatorOptions& options);

struct Simulation {
  World world;
  CameraRig rig;
  std::vector<TrajectoryPose> poses;  // T_world_cam of the left camera (= the body frame)
  ImageOptions image;
  DepthSensorOptions depth_sensor;
  uint64_t seed = 1;

  // The pair, ground-truth depth and regions of frame k (0 ≤ k < poses.size()).
  StereoFrame Render(std::size_t k) const;
  // The depth camera's pose on the rig: identity when its depth is registered to the left camera.
  Transform T_left_depth() const;
  // Frame k's depth-sensor output (depth_sensor.h); `frame` is Render(k), whose true depth it
  // perturbs when the depth is registered (else the depth camera's own view is rendered).
  SensorDepth SenseDepth(std::size_t k, const StereoFrame& frame) const;
};

Simulation MakeSimulation(const SimulatorOptions& options);

}  // namespace confmap::sim
