// confmap fuse-depth: fuse a TUM RGB-D depth sequence into a TSDF map and write its mesh.
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/jobs/depth_fusion.h"
#include "confmap/viz/viewer_script.h"

namespace confmap::cli {
namespace {

std::function<void()> SetupFuseDepth(CLI::App& app) {
  auto o = std::make_shared<DepthFusionOptions>();
  auto out = std::make_shared<std::string>();
  AddConfigOption(app, *o);
  app.add_option("--tum", o->tum, "TUM RGB-D folder (depth.txt, groundtruth.txt, optional rgb.txt)");
  app.add_option("--fx", o->fx, "Focal length x, pixels")->capture_default_str();
  app.add_option("--fy", o->fy, "Focal length y, pixels")->capture_default_str();
  app.add_option("--cx", o->cx, "Principal point x, pixels")->capture_default_str();
  app.add_option("--cy", o->cy, "Principal point y, pixels")->capture_default_str();
  app.add_option("--depth-scale", o->depth_scale, "Depth PNG units per metre")->capture_default_str();
  app.add_option("--voxel-size", o->tsdf.voxel_size, "Voxel edge, metres")->capture_default_str();
  app.add_option("--voxels-per-side", o->tsdf.voxels_per_side, "Voxels per block edge")->capture_default_str();
  app.add_option("--truncation", o->tsdf.truncation, "Truncation distance tau, metres (0 = 4 voxels)")->capture_default_str();
  app.add_option("--min-depth", o->tsdf.min_depth, "Ignore nearer depth, metres")->capture_default_str();
  app.add_option("--max-depth", o->tsdf.max_depth, "Ignore farther depth, metres")->capture_default_str();
  app.add_option("--max-weight", o->tsdf.max_weight, "Upper bound of a voxel's weight")->capture_default_str();
  AddEnumOption(app, "--integrator", o->tsdf.integrator, "TSDF integrator");
  AddEnumOption(app, "--distance", o->tsdf.distance, "Stored distance: along the ray or to the tangent plane");
  AddEnumOption(app, "--weighting", o->tsdf.weighting, "Measurement weight");
  AddEnumOption(app, "--weight-update", o->tsdf.weight_update, "Voxel weight update rule");
  app.add_option("--carving", o->tsdf.carving, "Revise observed voxels seen as free space")->capture_default_str();
  app.add_option("--min-weight", o->mesh.min_weight, "Mesh only voxels with at least this weight")->capture_default_str();
  AddEnumOption(app, "--mesh-color", o->mesh.color, "Mesh vertex colour");
  app.add_flag("--esdf", o->esdf.enabled, "Also build the ESDF (allocates free space) and write esdf.ply, esdf_slice.png");
  app.add_option("--esdf-max-distance", o->esdf.max_distance, "ESDF: farthest distance propagated, metres")
      ->capture_default_str();
  AddEnumOption(app, "--esdf-variant", o->esdf.variant, "ESDF distance propagation");
  app.add_option("--esdf-slice-height", o->esdf.slice_height, "ESDF: world height of the slice picture, metres")
      ->capture_default_str();
  AddMapOriginOption(app, o->origin);
  app.add_option("--threads", o->tsdf.threads, "Worker threads, 0 = all cores")->capture_default_str();
  app.add_option("--max-memory-mb", o->max_memory_mb,
                 "MiB the map's voxels may take: blocks far from the camera then move to a spill file and back "
                 "(without the ESDF); 0 = no cap, but refuse when the estimate exceeds the memory available")
      ->capture_default_str();
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    o->mesh.threads = o->tsdf.threads;
    o->esdf.threads = o->tsdf.threads;
    const DepthFusionReport r = RunDepthFusion(*o, *out);
    spdlog::info("fused {} frames: {:.2f} ms/frame integration, {} blocks, mesh {} triangles in {:.2f} s, peak {:.0f} MiB",
                 r.frames, 1e3 * r.integration_s / std::max<std::size_t>(1, r.frames), r.blocks, r.mesh_triangles,
                 r.mesh_s, r.peak_rss_mb);
    if (o->esdf.enabled)
      spdlog::info("ESDF: {0} observed voxels in {1:.2f} s; wrote {2}/esdf.ply {2}/esdf_slice.png", r.esdf_voxels,
                   r.esdf_s, *out);
    if (r.accuracy)
      spdlog::info("accuracy {:.1f} mm mean, {:.1f} mm RMSE; completeness {:.3f} at {:.0f} mm", 1e3 * r.accuracy->mean,
                   1e3 * r.accuracy->rmse, r.accuracy->completeness, 1e3 * r.accuracy->tolerance);
    spdlog::info("wrote {0}/mesh.ply {0}/mesh.glb {0}/surface_voxels.ply {1}{0}/trajectory.txt {0}/config.yaml "
                 "{0}/metrics.json",
                 *out, ViewerAvailable() ? *out + "/view.html " : "");
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(fuse_depth, "fuse-depth", "Fuse a TUM RGB-D depth sequence into a TSDF map and mesh it",
                         SetupFuseDepth);

}  // namespace confmap::cli
