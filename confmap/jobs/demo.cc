#include "confmap/jobs/demo.h"

#include <spdlog/spdlog.h>

#include "confmap/core/timer.h"
#include "confmap/core/atomic_file.h"
#include "confmap/sim/dataset.h"
#include "confmap/sim/material.h"

namespace confmap {

sim::SimulatorOptions DemoOptions::DefaultDemoSimulation() {
  sim::SimulatorOptions o;
  o.scene = sim::SceneKind::kTank;
  o.trajectory.laps = 1;
  o.trajectory.frames = 120;  // one lap; about a minute to render and a minute to map on 2 cores
  return o;
}

void MeanByRegion(const sim::Scene& scene, const PointCloud& cloud, const std::string& property,
                  std::map<std::string, double>& mean, std::map<std::string, std::size_t>& count, double max_distance) {
  const PointCloud::Property* values = nullptr;
  for (const auto& p : cloud.properties)
    if (p.name == property) values = &p;
  if (!values) return;
  std::map<std::string, double> sum;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const sim::Region region = scene.RegionNear(cloud.points[i].cast<double>(), max_distance);
    if (region == sim::Region::kNone) continue;
    const std::string& name = EnumToString(region);
    sum[name] += values->values[i];
    ++count[name];
  }
  for (const auto& [name, total] : sum) mean[name] = total / count[name];
}

DemoSummary RunDemo(const DemoOptions& options, const std::string& out_dir) {
  DemoSummary summary;
  summary.out = out_dir;
  summary.dataset = out_dir + "/dataset";
  EnsureDirectory(out_dir);
  Timer sim_timer;
  spdlog::info("demo: simulating {} frames of the {} scene into {}", options.simulator.trajectory.frames,
               EnumToString(options.simulator.scene), summary.dataset);
  sim::WriteDataset(options.simulator, summary.dataset, [](std::size_t done, std::size_t total) {
    if (done % 20 == 0 || done == total) spdlog::info("demo: simulated {}/{} frames", done, total);
  });
  summary.simulate_s = sim_timer.Seconds();

  RunOptions run = options.run;
  run.dataset = summary.dataset;
  Timer run_timer;
  PointCloud voxels;
  // The demo's data set lives in its own output folder by design, so it is read here rather than
  // through RunDataset, which refuses an output folder that holds its input.
  run.Validate();
  const StereoSequence sequence = ReadEurocSequence(run.dataset, run.calib, run.poses, run.frame_step, run.max_frames);
  summary.metrics = MapSequence(sequence, run, out_dir, nlohmann::json::object(), &voxels);
  summary.run_s = run_timer.Seconds();

  const sim::World world = sim::MakeSimulation(options.simulator).world;
  MeanByRegion(world.scene, voxels, "confidence", summary.confidence, summary.voxels);
  return summary;
}

}  // namespace confmap
