// The one sequence job behind `confmap run`, `confmap fuse-depth`, the demo and explore: a
// sequence of frames (a stereo pair or a depth image each, with a pose; frame_sources.h) and one
// RunOptions in; a mesh, confidence-coloured surface voxels, pictures, the page, the trajectory,
// the effective config and metrics.json out. Owns: the frame loop around the Mapper (read ahead,
// prepare, fuse), the memory check, checkpoints and resume, the ESDF policy, the output folder and
// every figure in metrics.json (docs/metrics.md, one schema for every input), including accuracy and
// confidence quality where the sequence has a ground-truth mesh. Does not own: reading a source's
// files or messages (frame_sources.h, ros/) or the mapping itself (pipeline/mapper.h).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/core/confidence_convention.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/jobs/frame_sources.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"

namespace confmap {

// A ROS 1 bag as the input of a run (read by ros/; the options live here so that one config.yaml
// describes a run whatever its input).
struct BagOptions {
  std::string path;                     // the .bag file; empty = the run reads `dataset`
  std::string left_topic, right_topic;  // sensor_msgs/Image or sensor_msgs/CompressedImage
  // Poses: a nav_msgs/Odometry, geometry_msgs/PoseStamped or geometry_msgs/TransformStamped topic,
  // or else the chain tf_parent → tf_child from /tf and /tf_static.
  std::string pose_topic;
  std::string tf_parent, tf_child;
  double max_pair_dt = 1e-3;            // seconds: a left and a right image pair when this close
  // Depth input instead of stereo (a depth camera, a network): sensor_msgs/Image in 32FC1 metres or
  // 16UC1 millimetres, the camera from the camera_info beside it, poses of its header's frame.
  std::string depth_topic;
  std::string confidence_topic;         // 32FC1 beside the depth, in `confidence_convention`; empty = a stand-in
  ConfidenceConvention confidence_convention = ConfidenceConvention::kUnit;
  // PLY to score against; empty = ground_truth_mesh_visible.ply or else ground_truth_mesh.ply beside the bag, if any
  std::string ground_truth_mesh;
};

template <class V>
void VisitFields(V& v, BagOptions& o) {
  v("path", o.path);
  v("left_topic", o.left_topic);
  v("right_topic", o.right_topic);
  v("pose_topic", o.pose_topic);
  v("tf_parent", o.tf_parent);
  v("tf_child", o.tf_child);
  v("max_pair_dt", o.max_pair_dt);
  v("depth_topic", o.depth_topic);
  v("confidence_topic", o.confidence_topic);
  v("confidence_convention", o.confidence_convention);
  v("ground_truth_mesh", o.ground_truth_mesh);
}

// The Mapper's options as a run starts from them: the plain struct's, with the mesh written grey
// (the confidence colours the voxels and pictures; mapper.mesh.color: intensity or confidence
// colours mesh.ply instead).
inline MapperOptions RunMapperDefaults() {
  MapperOptions o;
  o.mesh.color = MeshColor::kGrey;
  return o;
}

struct RunOptions {
  // The input: exactly one of these (ValidateInput).
  std::string dataset;         // EuRoC/ASL folder (holding mav0/)
  BagOptions bag;              // or a ROS bag
  TumOptions tum;              // or a TUM RGB-D depth folder (`confmap fuse-depth`)
  std::string calib;           // Kalibr camchain or OpenCV stereo YAML/XML; empty = the sensor.yaml files
  std::string poses;           // TUM trajectory of cam0; empty = the data set's ground truth
  int max_frames = 0;          // 0 = all
  int frame_step = 1;          // use every n-th frame
  int render_width = 1600;     // pixels of top.png / side.png
  std::string save_map;        // map file (.cmap) written at the end; empty = none
  int checkpoint_every = 0;    // also write save_map every this many frames; 0 = only at the end
  std::string resume;          // map file to continue: its map is loaded and frames up to its last stamp are skipped
  // Frames whose stereo runs at once: the next ones' while this one is fused, each with its own
  // matcher and its buffers. The map does not depend on it. 1 = one frame at a time.
  int frames_in_flight = 1;
  MapperOptions mapper = RunMapperDefaults();
  EvaluationOptions evaluation;
  // The preset the loader applied to `mapper` before the config file and the command line; not a
  // field of its own but the line that heads the echoed config.yaml (`preset: realtime`).
  Preset preset = kDefaultPreset;

  // Checks everything but the input (dataset, bag or tum), which its reader checks.
  void Validate() const;
  // Checks that exactly one input is given and that no option of another input is set (naming the
  // option and the input it belongs to).
  void ValidateInput() const;
  // Refuses an output folder that would write over the input: one that is, holds or lies inside
  // the data set or TUM folder, or that is or holds the bag's folder.
  void CheckOutputApart(const std::string& out_dir) const;
};

template <class V>
void VisitFields(V& v, RunOptions& o) {
  v("dataset", o.dataset);
  v("bag", o.bag);
  v("tum", o.tum);
  v("calib", o.calib);
  v("poses", o.poses);
  v("max_frames", o.max_frames);
  v("frame_step", o.frame_step);
  v("render_width", o.render_width);
  v("save_map", o.save_map);
  v("checkpoint_every", o.checkpoint_every);
  v("resume", o.resume);
  v("frames_in_flight", o.frames_in_flight);
  v("mapper", o.mapper);
  v("evaluation", o.evaluation);
}

// Maps an EuRoC/ASL folder (options.dataset), writing OUT/mesh.ply, mesh.glb, surface_voxels.ply,
// top.png, side.png, trajectory.txt, view.html, config.yaml (with the ESDF enabled also esdf.ply and
// esdf_slice.png) and, last, metrics.json (so a folder with metrics.json is complete). Ground truth
// is EuRoC's body pose, composed with the calibration's T_cam0_imu; docs/frames.md spells out the
// frames. Returns the metrics; the surface voxels (with their `confidence` property) go to
// `surface_voxels` if given.
nlohmann::json RunDataset(const RunOptions& options, const std::string& out_dir, PointCloud* surface_voxels = nullptr);

// Maps a TUM RGB-D depth folder (options.tum) through the same loop and into the same files.
nlohmann::json RunTum(const RunOptions& options, const std::string& out_dir);

// What a job built on the sequence job adds to the folder (explore: its plan and figures), so that
// metrics.json is still written once, last.
struct SequenceJobHooks {
  // The caller claimed the folder (OutputFolder) before writing files of its own into it.
  bool folder_claimed = false;
  std::string config_yaml;  // config.yaml as echoed; empty = the run's options
  // Writes the job's own files and adds its figures, after the run's outputs and before
  // config.yaml and metrics.json.
  std::function<void(nlohmann::json& metrics)> before_metrics;
};

// The run's frame loop and outputs over any sequence; `metrics` holds what the source already
// reports (its topics, counts) and comes back completed. A stereo sequence's metrics also hold the
// stereo stages' times and filtering; a depth sequence's its `depth_input` counts.
nlohmann::json MapSequence(const StereoSequence& sequence, const RunOptions& options, const std::string& out_dir,
                           nlohmann::json metrics = nlohmann::json::object(), PointCloud* surface_voxels = nullptr,
                           const SequenceJobHooks& hooks = {});
nlohmann::json MapSequence(const DepthSequence& sequence, const RunOptions& options, const std::string& out_dir,
                           nlohmann::json metrics = nlohmann::json::object(), PointCloud* surface_voxels = nullptr,
                           const SequenceJobHooks& hooks = {});

}  // namespace confmap
