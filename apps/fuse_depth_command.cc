// confmap fuse-depth: fuse a TUM RGB-D depth sequence into a TSDF map through the run's job, with
// the run's defaults, and write the run's outputs.
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/viz/viewer_script.h"

namespace confmap::cli {
namespace {

std::function<void()> SetupFuseDepth(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto out = std::make_shared<std::string>();
  o->preset = AddPresetAndConfigOptions(app, *o, o->mapper);
  MapperOptions& m = o->mapper;
  app.add_option("--tum", o->tum.path, "TUM RGB-D folder (depth.txt, groundtruth.txt, optional rgb.txt, confidence.txt)");
  app.add_option("--fx", o->tum.fx, "Focal length x, pixels")->capture_default_str();
  app.add_option("--fy", o->tum.fy, "Focal length y, pixels")->capture_default_str();
  app.add_option("--cx", o->tum.cx, "Principal point x, pixels")->capture_default_str();
  app.add_option("--cy", o->tum.cy, "Principal point y, pixels")->capture_default_str();
  app.add_option("--depth-scale", o->tum.depth_scale, "Depth PNG units per metre")->capture_default_str();
  AddJobOptions(app, *o);
  AddMapOptions(app, m);
  app.add_option("--voxels-per-side", m.tsdf.voxels_per_side, "Voxels per block edge")->capture_default_str();
  app.add_option("--min-depth", m.tsdf.min_depth, "Ignore nearer depth, metres")->capture_default_str();
  app.add_option("--max-weight", m.tsdf.max_weight, "Upper bound of a voxel's weight")->capture_default_str();
  AddEnumOption(app, "--distance", m.tsdf.distance, "Stored distance: along the ray or to the tangent plane");
  app.add_option("--carving", m.tsdf.carving, "Revise observed voxels seen as free space")->capture_default_str();
  AddEnumOption(app, "--mesh-color", m.mesh.color, "Mesh vertex colour");
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    const nlohmann::json m = RunTum(*o, *out);
    LogRunSummary(m, *out);
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(fuse_depth, "fuse-depth",
                         "Fuse a TUM RGB-D depth sequence into a TSDF map as run maps stereo, and mesh it",
                         SetupFuseDepth);

}  // namespace confmap::cli
