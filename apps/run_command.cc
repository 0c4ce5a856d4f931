// confmap run: map an EuRoC-layout stereo data set or a ROS 1 bag with confidence.
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/viz/viewer_script.h"
#include "confmap/jobs/dataset_run.h"
#ifdef CONFMAP_WITH_ROS
#include "ros/bag_run.h"
#endif

namespace confmap::cli {

void AddMapOptions(CLI::App& app, MapperOptions& o) {
  app.add_option("--voxel-size", o.tsdf.voxel_size, "Voxel edge, metres")->capture_default_str();
  app.add_option("--truncation", o.tsdf.truncation, "Truncation distance tau, metres (0 = 4 voxels)")->capture_default_str();
  app.add_option("--max-depth", o.tsdf.max_depth, "Fuse depth up to this, metres")->capture_default_str();
  AddEnumOption(app, "--integrator", o.tsdf.integrator, "TSDF integrator");
  AddEnumOption(app, "--weighting", o.tsdf.weighting, "Measurement weight");
  AddEnumOption(app, "--weight-update", o.tsdf.weight_update, "Voxel weight update rule");
  app.add_option("--min-weight", o.mesh.min_weight, "Mesh only voxels with at least this weight")->capture_default_str();
  app.add_option("--mesh-min-confidence", o.mesh.min_confidence, "Mesh only voxels with at least this confidence")
      ->capture_default_str();
  app.add_flag("--esdf", o.esdf.enabled, "Also build the ESDF (allocates free space; esdf.ply, esdf_slice.png)");
  app.add_option("--esdf-max-distance", o.esdf.max_distance, "ESDF maximum distance, metres")->capture_default_str();
  AddEnumOption(app, "--esdf-variant", o.esdf.variant, "ESDF propagation");
  app.add_option("--esdf-slice-height", o.esdf.slice_height, "World z of esdf_slice.png, metres")->capture_default_str();
  AddMapOriginOption(app, o.origin);
  app.add_option("--threads", o.threads, "Worker threads for every stage, 0 = all cores")->capture_default_str();
  app.add_option("--max-memory-mb", o.max_memory_mb,
                 "MiB the map's voxels may take: blocks far from the camera then move to a spill file and back "
                 "(without the ESDF); 0 = no cap, but refuse when the estimate exceeds the memory available")
      ->capture_default_str();
}

void AddJobOptions(CLI::App& app, RunOptions& o) {
  app.add_option("--max-frames", o.max_frames, "Use at most this many frames, 0 = all")->capture_default_str();
  app.add_option("--frame-step", o.frame_step, "Use every n-th frame")->capture_default_str();
  app.add_option("--save-map", o.save_map, "Also write the map as a map file (.cmap) for mesh, info, merge and --resume");
  app.add_option("--checkpoint-every", o.checkpoint_every, "Write --save-map every this many frames too, 0 = only at the end")
      ->capture_default_str();
  app.add_option("--resume", o.resume, "Continue the map in this map file with the frames after its last one");
  app.add_option("--tolerance", o.evaluation.tolerance, "Completeness tolerance against ground truth, metres")
      ->capture_default_str();
}

void AddMapperOptions(CLI::App& app, MapperOptions& o) {
  AddEnumOption(app, "--matcher", o.stereo.matcher, "Stereo matcher");
  app.add_option_function<std::string>(
      "--weights",
      [&o](const std::string& path) {
        o.stereo.raft.weights = path;
        o.stereo.matcher = MatcherKind::kRaft;
      },
      "RAFT-Stereo checkpoint (.pth as the official code saves it); selects --matcher raft");
  app.add_option("--num-disparities", o.stereo.sgbm.num_disparities, "SGBM disparity range, pixels")->capture_default_str();
  AddEnumOption(app, "--sgbm-mode", o.stereo.sgbm.mode,
                "Classical matcher: an OpenCV SGBM variant, or census (confmap's own SGM, both views in one pass)");
  AddEnumOption(app, "--confidence", o.stereo.confidence.mode, "Stereo confidence");
  app.add_option("--min-confidence", o.stereo.depth.min_confidence, "Drop depth below this confidence")->capture_default_str();
  app.add_option("--z-max", o.stereo.depth.z_max, "Drop stereo depth beyond this, metres")->capture_default_str();
  app.add_option("--rectify-alpha", o.rectify.alpha,
                 "Rectification of raw rigs: 0 crops to pixels valid in both views, 1 keeps all")->capture_default_str();
  AddMapOptions(app, o);
}

// The figures a user looks for first, from metrics.json.
void LogRunSummary(const nlohmann::json& m, const std::string& out) {
  spdlog::info("{} frames at {:.2f} frames/s; {} surface voxels, mean confidence {:.3f}", m["frames"].get<int>(),
               m["fps"].get<double>(), m["map"]["surface_voxels"].get<int>(), m["mean_voxel_confidence"].get<double>());
  if (m.contains("accuracy_missing")) spdlog::warn("no accuracy: {}", m["accuracy_missing"].get<std::string>());
  if (m.contains("accuracy_mean_m") && m["accuracy_mean_m"].is_number())
    spdlog::info("accuracy {:.1f} mm mean, {:.1f} mm RMSE; completeness {:.3f} at {:.0f} mm",
                 1e3 * m["accuracy_mean_m"].get<double>(), 1e3 * m["accuracy_rmse_m"].get<double>(),
                 m["completeness"].get<double>(), 1e3 * m["completeness_tolerance_m"].get<double>());
  if (m.contains("map_confidence_auc"))  // absent when no voxel passes the mesh thresholds
    spdlog::info("map confidence AUC {:.4f} (optimal {:.4f}, random {:.4f})", m["map_confidence_auc"].get<double>(),
                 m["map_confidence_auc_optimal"].get<double>(), m["map_confidence_auc_random"].get<double>());
  if (m.contains("map_confidence_auc_all") && m["accuracy_mean_m_unthresholded"].is_number())
    spdlog::info("before the mesh thresholds: accuracy {:.1f} mm mean, completeness {:.3f}; map confidence AUC {:.4f} "
                 "(optimal {:.4f}, random {:.4f})",
                 1e3 * m["accuracy_mean_m_unthresholded"].get<double>(), m["completeness_unthresholded"].get<double>(),
                 m["map_confidence_auc_all"].get<double>(), m["map_confidence_auc_all_optimal"].get<double>(),
                 m["map_confidence_auc_all_random"].get<double>());
  if (m.contains("esdf_voxels"))
    spdlog::info("ESDF: {} observed voxels in {:.2f} s", m["esdf_voxels"].get<std::size_t>(), m["esdf_s"].get<double>());
  spdlog::info("wrote {0}/mesh.ply {0}/mesh.glb {0}/surface_voxels.ply {0}/top.png {0}/side.png {1}{0}/trajectory.txt "
               "{0}/config.yaml {0}/metrics.json",
               out, ViewerAvailable() ? out + "/view.html " : "");
}

namespace {

// The bag input's options (ROS 1 bags need no master).
void AddBagOptions(CLI::App& app, RunOptions& o) {
  app.add_option("--bag", o.bag.path, "ROS 1 bag to map instead of --dataset (no master needed)");
  app.add_option("--left-topic", o.bag.left_topic, "Bag: left images (sensor_msgs/Image or CompressedImage)");
  app.add_option("--right-topic", o.bag.right_topic, "Bag: right images");
  app.add_option("--pose-topic", o.bag.pose_topic,
                 "Bag: poses (nav_msgs/Odometry, geometry_msgs/PoseStamped or TransformStamped)");
  app.add_option_function<std::vector<std::string>>(
         "--tf-frames",
         [&o](const std::vector<std::string>& frames) {
           o.bag.tf_parent = frames[0];
           o.bag.tf_child = frames[1];
         },
         "Bag: poses as the TF chain PARENT CHILD from /tf and /tf_static")
      ->expected(2);
  app.add_option("--max-pair-dt", o.bag.max_pair_dt, "Bag: pair left and right images this close, seconds")
      ->capture_default_str();
  app.add_option("--depth-topic", o.bag.depth_topic,
                 "Bag: map depth images (32FC1 metres or 16UC1 millimetres, camera_info beside them) instead of stereo");
  app.add_option("--confidence-topic", o.bag.confidence_topic,
                 "Bag: the depth's confidence (32FC1); without it, each pixel's agreement with its neighbours");
  AddEnumOption(app, "--confidence-convention", o.bag.confidence_convention,
                "Bag: unit [0, 1] or zed (0-100, lower = more confident)");
  app.add_option("--ground-truth", o.bag.ground_truth_mesh,
                 "Bag: ground-truth mesh (PLY) to score against; default ground_truth_mesh_visible.ply (or ground_truth_mesh.ply) beside the bag");
}

std::function<void()> SetupRun(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto out = std::make_shared<std::string>();
  o->preset = AddPresetAndConfigOptions(app, *o, o->mapper);
  app.add_option("--dataset", o->dataset, "EuRoC/ASL data set folder (holding mav0/)");
  AddBagOptions(app, *o);
  app.add_option("--calib", o->calib,
                 "Stereo calibration instead of the sensor.yaml files: Kalibr camchain (pinhole-radtan or "
                 "pinhole-equi, T_cn_cnm1, T_cam_imu) or OpenCV stereo YAML/XML (K1 D1 K2 D2 R T)");
  app.add_option("--poses", o->poses, "TUM trajectory of cam0 (t tx ty tz qx qy qz qw); default: the ground truth");
  AddJobOptions(app, *o);
  app.add_option("--frames-in-flight", o->frames_in_flight,
                 "Frames whose stereo runs at once, each with its own matcher (more memory; for more cores than "
                 "SGBM keeps busy); 1 = one at a time; the map is the same")
      ->capture_default_str();
  AddMapperOptions(app, o->mapper);
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    o->ValidateInput();
    nlohmann::json m;
    if (!o->tum.path.empty()) {
      m = RunTum(*o, *out);
    } else if (!o->bag.path.empty()) {
#ifdef CONFMAP_WITH_ROS
      m = ros1::RunBag(*o, *out);
#else
      Fail("--bag: this build has no ROS 1 support (build with -DCONFMAP_WITH_ROS=ON)");
#endif
    } else {
      m = RunDataset(*o, *out);
    }
    LogRunSummary(m, *out);
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(run, "run", "Map an EuRoC-layout stereo data set or a ROS bag with per-voxel confidence",
                         SetupRun);

}  // namespace confmap::cli
