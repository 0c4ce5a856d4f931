#include "confmap/jobs/depth_fusion.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "confmap/core/error.h"
#include "confmap/pipeline/map_memory.h"
#include "confmap/core/options.h"
#include "confmap/core/progress.h"
#include "confmap/core/timer.h"
#include "confmap/core/atomic_file.h"
#include "confmap/io/ply.h"
#include "confmap/esdf/esdf_query.h"
#include "confmap/io/tum.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/viz/esdf_slice.h"
#include "confmap/jobs/view_outputs.h"
#include "confmap/viz/map_render.h"

namespace confmap {

void DepthFusionOptions::Validate() const {
  if (tum.empty()) Fail("--tum: a TUM RGB-D folder is required");
  for (auto [value, name] : {std::pair{fx, "--fx"}, std::pair{fy, "--fy"}, std::pair{cx, "--cx"}, std::pair{cy, "--cy"}})
    if (std::isnan(value)) Fail("{}: is required (camera intrinsics, pixels)", name);
  for (auto [value, name] : {std::pair{fx, "--fx"}, std::pair{fy, "--fy"}})
    if (!(std::isfinite(value) && value > 0)) Fail("{}: must be a positive focal length in pixels, got {}", name, value);
  for (auto [value, name] : {std::pair{cx, "--cx"}, std::pair{cy, "--cy"}})
    if (!(std::isfinite(value) && value >= 0)) Fail("{}: must be a principal point coordinate in pixels, got {}", name, value);
  if (!(depth_scale > 0)) Fail("--depth-scale: must be positive, got {}", depth_scale);
  if (!(max_time_difference > 0)) Fail("max_time_difference: must be positive, got {}", max_time_difference);
  tsdf.Validate("tsdf");
  esdf.Validate("esdf");
  mesh.Validate("mesh");
}

namespace {

// The depth camera: the options' intrinsics at the size of the first depth image (every later one
// must match it).
PinholeCamera DepthCamera(const DepthFusionOptions& options, const std::vector<TumFrame>& frames) {
  const cv::Mat first = cv::imread(frames.front().depth_path, cv::IMREAD_ANYDEPTH);
  if (first.empty()) Fail("{}: cannot read depth image", frames.front().depth_path);
  PinholeCamera camera{options.fx, options.fy, options.cx, options.cy, first.cols, first.rows};
  camera.Validate("camera");
  return camera;
}

// As in `run`: a cap without the ESDF turns eviction on, and then one view's map must fit.
// Returns whether eviction is on.
bool CheckMemory(const DepthFusionOptions& options, const DepthSequence& sequence) {
  const bool evict = options.max_memory_mb > 0 && !options.esdf.enabled;
  std::vector<Transform> path(sequence.T_world_cam.begin(), sequence.T_world_cam.begin() + (evict ? 1 : sequence.T_world_cam.size()));
  const bool free_space = options.esdf.enabled || options.tsdf.allocate_free_space;
  CheckMapMemory(EstimateMapMemory(options.tsdf, free_space, options.esdf.enabled, sequence.camera, path), options.tsdf,
                 options.max_memory_mb, "--max-memory-mb");
  return evict;
}

DepthFrame ReadTumFrame(const TumFrame& f, const DepthFusionOptions& options, const PinholeCamera& camera) {
  DepthFrame frame;
  frame.depth = ReadDepthPng(f.depth_path, options.depth_scale, camera.width, camera.height);
  if (!f.confidence_path.empty()) frame.confidence = ReadConfidencePng(f.confidence_path, camera.width, camera.height);
  if (!f.intensity_path.empty()) {
    frame.intensity = cv::imread(f.intensity_path, cv::IMREAD_GRAYSCALE);
    if (frame.intensity.empty()) Fail("{}: cannot read image", f.intensity_path);
    if (frame.intensity.size() != frame.depth.size())
      Fail("{}: image is {}x{}, expected {}x{} like the depth", f.intensity_path, frame.intensity.cols,
           frame.intensity.rows, camera.width, camera.height);
  }
  return frame;
}

nlohmann::json Metrics(const DepthFusionReport& report, const DepthFusionOptions& options, const GridGeometry& grid) {
  nlohmann::json metrics = {
      {"frames", report.frames},
      {"integration_s", report.integration_s},
      {"integration_ms_per_frame", 1e3 * report.integration_s / std::max<std::size_t>(1, report.frames)},
      {"mesh_s", report.mesh_s},
      {"blocks", report.blocks},
      {"bytes_per_voxel", TsdfLayer::BytesPerVoxel()},
      {"bytes_per_block", grid.voxels_per_block() * TsdfLayer::BytesPerVoxel()},
      {"mesh_vertices", report.mesh_vertices},
      {"mesh_triangles", report.mesh_triangles},
      {"surface_voxels", report.surface_voxels},
      {"peak_rss_mb", report.peak_rss_mb}};
  if (report.accuracy) {
    metrics["accuracy_mean_m"] = report.accuracy->mean;
    metrics["accuracy_rmse_m"] = report.accuracy->rmse;
    metrics["accuracy_p90_m"] = report.accuracy->p90;
    metrics["completeness"] = report.accuracy->completeness;
    metrics["completeness_tolerance_m"] = report.accuracy->tolerance;
  }
  if (options.esdf.enabled) {
    metrics["esdf_s"] = report.esdf_s;
    metrics["esdf_voxels"] = report.esdf_voxels;
    metrics["esdf_bytes_per_block"] = grid.voxels_per_block() * EsdfLayer::BytesPerVoxel();
  }
  return metrics;
}

// The page of the map: every observed surface (the slider thresholds), the camera path.
ViewData DepthView(Mapper& mapper, const DepthSequence& sequence, const DepthFusionOptions& options,
                   const std::string& out_dir, const nlohmann::json& metrics) {
  ViewData view;
  view.title = std::filesystem::path(out_dir).lexically_normal().filename().string();
  MeshOptions all = options.mesh;
  all.min_weight = MeshOptions().min_weight;
  all.min_confidence = 0.0f;
  view.mesh = mapper.ExtractMesh(all);
  view.voxels = mapper.SurfaceVoxels(all);
  for (const Transform& T : sequence.T_world_cam) view.trajectory.push_back((T.translation() - mapper.origin().vector()).cast<float>());
  view.voxel_size = options.tsdf.voxel_size;
  view.confidence_min = options.mesh.confidence_min;
  view.confidence_max = options.mesh.confidence_max;
  view.metrics = metrics;
  return view;
}

// The map's outputs, with their sizes and times in `report`; config.yaml and metrics.json last.
void WriteOutputs(Mapper& mapper, const DepthSequence& sequence, const DepthFusionOptions& options,
                  const std::string& out_dir, const std::function<std::string(const TsdfOptions&)>& config_yaml,
                  const std::function<nlohmann::json()>& extra_metrics, DepthFusionReport& report) {
  Timer mesh_timer;
  const Mesh mesh = mapper.ExtractMesh();
  report.mesh_s = mesh_timer.Seconds();
  const PointCloud voxels = mapper.SurfaceVoxels();
  report.blocks = mapper.tsdf().size();
  report.mesh_vertices = mesh.vertices.size();
  report.mesh_triangles = mesh.triangles.size();
  report.surface_voxels = voxels.points.size();
  if (!sequence.ground_truth_mesh.empty()) {
    Mesh truth = ReadPlyMesh(sequence.ground_truth_mesh);
    report.accuracy = EvaluateMesh(mesh, truth, options.evaluation.tolerance, options.evaluation.sample_spacing);
  }
  // An offline job needs the field once, for the final map: one batch update beats one per frame.
  if (options.esdf.enabled) report.esdf_s = 1e-3 * mapper.RebuildEsdf();
  PointCloud esdf_cloud = options.esdf.enabled ? ExtractEsdfCloud(mapper.esdf()) : PointCloud{};
  esdf_cloud.origin = mapper.origin().vector();
  report.esdf_voxels = esdf_cloud.points.size();
  report.peak_rss_mb = PeakRssMb();
  nlohmann::json metrics = Metrics(report, options, mapper.tsdf().geometry());
  metrics["map_origin"] = {mapper.origin().x, mapper.origin().y, mapper.origin().z};
  if (!sequence.ground_truth_mesh.empty()) metrics["ground_truth_mesh"] = sequence.ground_truth_mesh;
  if (extra_metrics) metrics.update(extra_metrics());

  WritePly(out_dir + "/mesh.ply", mesh);
  WriteConfidenceGlb(out_dir + "/mesh.glb", mesh, options.mesh.confidence_min, options.mesh.confidence_max);
  WritePly(out_dir + "/surface_voxels.ply", voxels);
  if (options.esdf.enabled) {
    WritePly(out_dir + "/esdf.ply", esdf_cloud);
    WritePng(out_dir + "/esdf_slice.png",
             RenderEsdfSlice(mapper.esdf(), {options.esdf.slice_height, options.esdf.max_distance, 4}));
  } else {
    RemoveStaleOutputs(out_dir, {"esdf.ply", "esdf_slice.png"});
  }
  std::vector<StampedPose> poses;
  for (std::size_t i = 0; i < sequence.T_world_cam.size(); ++i) poses.push_back({sequence.times[i], sequence.T_world_cam[i]});
  WriteTumTrajectory(out_dir + "/trajectory.txt", poses);
  if (!WriteView(out_dir, DepthView(mapper, sequence, options, out_dir, metrics))) RemoveStaleOutputs(out_dir, {"view.html"});
  WriteTextFileAtomically(out_dir + "/config.yaml", config_yaml(mapper.options().tsdf));
  WriteTextFileAtomically(out_dir + "/metrics.json", metrics.dump(2) + "\n");
  report.metrics = std::move(metrics);
}

}  // namespace

DepthSequence ReadTumDepthSequence(const DepthFusionOptions& options) {
  int skipped = 0;
  auto frames = std::make_shared<const std::vector<TumFrame>>(ReadTumRgbd(options.tum, options.max_time_difference, &skipped));
  if (skipped > 0) spdlog::warn("{}: {} depth images have no pose within {} s and are skipped", options.tum, skipped,
                                options.max_time_difference);
  DepthSequence sequence;
  sequence.camera = DepthCamera(options, *frames);
  for (const TumFrame& f : *frames) {
    sequence.T_world_cam.push_back(f.T_world_cam);
    sequence.times.push_back(f.time);
  }
  sequence.read = [frames, options, camera = sequence.camera](std::size_t i) { return ReadTumFrame((*frames)[i], options, camera); };
  // A simulated folder carries its truth (the part its frames saw, else all of it).
  for (const char* name : {"ground_truth_mesh_visible.ply", "ground_truth_mesh.ply"}) {
    const std::filesystem::path beside = std::filesystem::path(options.tum) / name;
    if (std::filesystem::is_regular_file(beside)) {
      sequence.ground_truth_mesh = beside.string();
      break;
    }
  }
  return sequence;
}

DepthFusionReport FuseDepthSequence(const DepthSequence& sequence, const DepthFusionOptions& options,
                                    const std::string& out_dir,
                                    const std::function<std::string(const TsdfOptions&)>& config_yaml,
                                    const std::function<nlohmann::json()>& extra_metrics) {
  const bool evict = CheckMemory(options, sequence);
  const OutputFolder folder(out_dir);

  MapperOptions mapper_options;
  mapper_options.tsdf = options.tsdf;
  mapper_options.mesh = options.mesh;
  mapper_options.esdf = options.esdf;
  mapper_options.max_memory_mb = options.max_memory_mb;
  mapper_options.origin = options.origin;
  Mapper mapper(mapper_options, sequence.camera);
  if (evict) mapper.EnableEviction(out_dir + "/map.spill.tmp-" + std::to_string(::getpid()));
  DepthFusionReport report;
  const std::size_t n = sequence.T_world_cam.size();
  ProgressLine progress("fuse-depth", n);
  for (std::size_t i = 0; i < n; ++i) {
    report.integration_s += 1e-3 * mapper.IntegrateDepth(sequence.read(i), sequence.T_world_cam[i]).integration_ms;
    ++report.frames;
    progress.Update(report.frames, fmt::format("{:.1f} ms/frame integration", 1e3 * report.integration_s / report.frames));
  }
  progress.Finish();
  WriteOutputs(mapper, sequence, options, out_dir, config_yaml, extra_metrics, report);
  return report;
}

DepthFusionReport RunDepthFusion(const DepthFusionOptions& options, const std::string& out_dir) {
  options.Validate();
  const DepthSequence sequence = ReadTumDepthSequence(options);
  return FuseDepthSequence(sequence, options, out_dir, [&options](const TsdfOptions& effective) {
    DepthFusionOptions echoed = options;  // the Mapper's rule: the ESDF makes the TSDF keep free space
    echoed.tsdf = effective;
    return OptionsToYaml(echoed);
  });
}

}  // namespace confmap
