#include "confmap/jobs/depth_fusion.h"

#include <unistd.h>

#include <cmath>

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
bool CheckMemory(const DepthFusionOptions& options, const PinholeCamera& camera, const std::vector<TumFrame>& frames) {
  const bool evict = options.max_memory_mb > 0 && !options.esdf.enabled;
  std::vector<Transform> path;
  for (const TumFrame& f : frames) {
    path.push_back(f.T_world_cam);
    if (evict) break;
  }
  const bool free_space = options.esdf.enabled || options.tsdf.allocate_free_space;
  CheckMapMemory(EstimateMapMemory(options.tsdf, free_space, options.esdf.enabled, camera, path), options.tsdf,
                 options.max_memory_mb, "--max-memory-mb");
  return evict;
}

DepthFrame ReadFrame(const TumFrame& f, const DepthFusionOptions& options, const PinholeCamera& camera) {
  DepthFrame frame;
  frame.depth = ReadDepthPng(f.depth_path, options.depth_scale, camera.width, camera.height);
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
  if (options.esdf.enabled) {
    metrics["esdf_s"] = report.esdf_s;
    metrics["esdf_voxels"] = report.esdf_voxels;
    metrics["esdf_bytes_per_block"] = grid.voxels_per_block() * EsdfLayer::BytesPerVoxel();
  }
  return metrics;
}

// The map's outputs, with their sizes and times in `report`; metrics.json last.
void WriteOutputs(Mapper& mapper, const DepthFusionOptions& options, const std::string& out_dir,
                  DepthFusionReport& report) {
  Timer mesh_timer;
  const Mesh mesh = mapper.ExtractMesh();
  report.mesh_s = mesh_timer.Seconds();
  const PointCloud voxels = mapper.SurfaceVoxels();
  report.blocks = mapper.tsdf().size();
  report.mesh_vertices = mesh.vertices.size();
  report.mesh_triangles = mesh.triangles.size();
  report.surface_voxels = voxels.points.size();
  // An offline job needs the field once, for the final map: one batch update beats one per frame.
  if (options.esdf.enabled) report.esdf_s = 1e-3 * mapper.RebuildEsdf();
  PointCloud esdf_cloud = options.esdf.enabled ? ExtractEsdfCloud(mapper.esdf()) : PointCloud{};
  esdf_cloud.origin = mapper.origin().vector();
  report.esdf_voxels = esdf_cloud.points.size();
  report.peak_rss_mb = PeakRssMb();

  WritePly(out_dir + "/mesh.ply", mesh);
  WritePly(out_dir + "/surface_voxels.ply", voxels);
  if (options.esdf.enabled) {
    WritePly(out_dir + "/esdf.ply", esdf_cloud);
    WritePng(out_dir + "/esdf_slice.png",
             RenderEsdfSlice(mapper.esdf(), {options.esdf.slice_height, options.esdf.max_distance, 4}));
  } else {
    RemoveStaleOutputs(out_dir, {"esdf.ply", "esdf_slice.png"});
  }
  DepthFusionOptions effective = options;  // the Mapper's rule: the ESDF makes the TSDF keep free space
  effective.tsdf = mapper.options().tsdf;
  WriteTextFileAtomically(out_dir + "/config.yaml", OptionsToYaml(effective));
  WriteTextFileAtomically(out_dir + "/metrics.json", Metrics(report, options, mapper.tsdf().geometry()).dump(2) + "\n");
}

}  // namespace

DepthFusionReport RunDepthFusion(const DepthFusionOptions& options, const std::string& out_dir) {
  options.Validate();
  int skipped = 0;
  const std::vector<TumFrame> frames = ReadTumRgbd(options.tum, options.max_time_difference, &skipped);
  if (skipped > 0) spdlog::warn("{}: {} depth images have no pose within {} s and are skipped", options.tum, skipped,
                                options.max_time_difference);
  const PinholeCamera camera = DepthCamera(options, frames);
  const bool evict = CheckMemory(options, camera, frames);
  const OutputFolder folder(out_dir);

  MapperOptions mapper_options;
  mapper_options.tsdf = options.tsdf;
  mapper_options.mesh = options.mesh;
  mapper_options.esdf = options.esdf;
  mapper_options.max_memory_mb = options.max_memory_mb;
  mapper_options.origin = options.origin;
  Mapper mapper(mapper_options, camera);
  if (evict) mapper.EnableEviction(out_dir + "/map.spill.tmp-" + std::to_string(::getpid()));
  DepthFusionReport report;
  ProgressLine progress("fuse-depth", frames.size());
  for (const TumFrame& f : frames) {
    report.integration_s += 1e-3 * mapper.IntegrateDepth(ReadFrame(f, options, camera), f.T_world_cam).integration_ms;
    ++report.frames;
    progress.Update(report.frames, fmt::format("{:.1f} ms/frame integration", 1e3 * report.integration_s / report.frames));
  }
  progress.Finish();
  WriteOutputs(mapper, options, out_dir, report);
  return report;
}

}  // namespace confmap
