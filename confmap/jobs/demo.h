// `confmap demo`: the whole method on a fresh machine, with nothing to download. Owns: a short
// simulated tank lap written as an EuRoC data set, the mapping run on it, and a summary of what
// the map's confidence says per kind of surface (texture-rich walls and floor, the dark
// texture-poor patch, objects) against the simulator's ground truth.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "confmap/jobs/dataset_run.h"
#include "confmap/sim/simulator.h"

namespace confmap {

struct DemoOptions {
  sim::SimulatorOptions simulator = DefaultDemoSimulation();
  RunOptions run;

  static sim::SimulatorOptions DefaultDemoSimulation();
};

struct DemoSummary {
  nlohmann::json metrics;                      // as in metrics.json
  std::map<std::string, double> confidence;    // mean surface-voxel confidence per region
  std::map<std::string, std::size_t> voxels;   // surface voxels per region
  double simulate_s = 0, run_s = 0;
  std::string dataset, out;
};

// Writes OUT/dataset (the simulated sequence) and the run's outputs into OUT.
DemoSummary RunDemo(const DemoOptions& options, const std::string& out_dir);

// Mean of `values` over the points nearest each region of the world (regions named as in
// sim/material.h; points farther than max_distance from any surface are skipped).
void MeanByRegion(const sim::Scene& scene, const PointCloud& cloud, const std::string& property,
                  std::map<std::string, double>& mean, std::map<std::string, std::size_t>& count,
                  double max_distance = 0.15);

}  // namespace confmap
