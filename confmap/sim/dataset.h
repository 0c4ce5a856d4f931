// Writing a simulation to disk in the layouts other tools read. Owns: the EuRoC/ASL layout (stereo
// images, sensor.yaml, ground-truth poses, plus ground-truth depth and region labels of the left
// camera), the TUM RGB-D layout (left image, depth ×5000, groundtruth.txt, intrinsics), and the
// ground-truth mesh (all of it, and the part the trajectory saw) and echoed options beside them. Every file is written atomically; the index
// files (data.csv, rgb.txt, …) come last, so an interrupted run never looks finished.
// Does not own: rendering (simulator.h) or reading data sets back (io/ and jobs/frame_sources.h).
//
// EuRoC layout under OUT:
//   mav0/cam0/data/<ns>.png, mav0/cam0/data.csv, mav0/cam0/sensor.yaml   left, 8-bit grey
//   mav0/cam1/...                                                         right (T_BS: +baseline in x)
//   mav0/depth0/data/<ns>.png, data.csv, sensor.yaml   z-depth of cam0, 16-bit millimetres, 0 = none
//   mav0/region0/data/<ns>.png, data.csv               Region label of cam0's pixels (8-bit)
//   mav0/state_groundtruth_estimate0/data.csv          body (= cam0) pose in the world, EuRoC columns
//   ground_truth_mesh.ply, ground_truth_mesh_visible.ply, simulation.yaml
// TUM layout under OUT:
//   rgb.txt, rgb/<t>.png (left image), depth.txt, depth/<t>.png (16-bit, metres × 5000, 0 = none or
//   beyond 13.1 m), groundtruth.txt (t tx ty tz qx qy qz qw, camera to world), intrinsics.txt
//   (fx fy cx cy width height), ground_truth_mesh.ply, ground_truth_mesh_visible.ply, simulation.yaml;
//   with depth_sensor.enabled, depth/ holds the depth sensor's depth (depth_sensor.h) instead of the
//   true depth, and confidence.txt, confidence/<t>.png (16-bit, confidence × 65535) its confidence
// ground_truth_mesh_visible.ply holds the faces some left frame saw unoccluded within
// visible_range: the surface a map of the sequence could at best be complete against.
#pragma once

#include <functional>
#include <string>

#include "confmap/sim/simulator.h"
#include "confmap/sim/visibility.h"

namespace confmap::sim {

// Called after each frame is written: (frames done, frames in all).
using Progress = std::function<void(std::size_t, std::size_t)>;

struct DatasetPaths {
  std::string root;          // OUT
  std::string mesh;          // OUT/ground_truth_mesh.ply
  std::string visible_mesh;  // OUT/ground_truth_mesh_visible.ply
  std::size_t frames = 0;
};

// The ground truth every layout carries: OUT/ground_truth_mesh.ply at once (a bad scene fails
// before any frame is rendered), the part of it the left frames see (Add each frame's true depth),
// and simulation.yaml (Finish, before the layout's own index files).
class GroundTruthWriter {
 public:
  GroundTruthWriter(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir);
  void Add(std::size_t k, const cv::Mat& depth);
  DatasetPaths Finish(const SimulatorOptions& options);

 private:
  const Simulation& sim_;
  double range_;
  std::string out_dir_;
  Mesh mesh_;
  VisibilityMarker seen_;
};

// `options` are those `sim` was made from: they give the mesh resolution and visible range, and
// are echoed into simulation.yaml.
DatasetPaths WriteEuroc(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir,
                        const Progress& progress = {});
DatasetPaths WriteTum(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir,
                      const Progress& progress = {});

// Makes `out_dir` ready for a new simulated data set: removes what an earlier `confmap simulate`
// wrote there (its simulation.yaml marks the folder as one), so two runs never mix frames, sizes
// or formats. Refuses, naming the folder, one that holds a data set simulate did not write (a
// mav0/, rgb/, depth/ or sequence.bag without simulation.yaml): a real recording is never deleted.
// Callers lock the folder first (OutputFolder).
void ClearSimulationFolder(const std::string& out_dir);

// Builds the simulation from `options` and writes it in options.format.
DatasetPaths WriteDataset(const SimulatorOptions& options, const std::string& out_dir, const Progress& progress = {});

// EuRoC nanosecond stamps as TUM seconds ("1.100000"), the name TUM files use.
std::string TumStamp(int64_t stamp_ns);

}  // namespace confmap::sim
