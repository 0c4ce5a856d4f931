// confmap mesh / info / merge: work on saved map files (.cmap, docs/map_format.md) without the
// images that made them.
#include <cstdio>
#include <filesystem>
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/jobs/map_tools.h"

namespace confmap::cli {
namespace {

std::function<void()> SetupMesh(CLI::App& app) {
  auto o = std::make_shared<MeshMapOptions>();
  auto out = std::make_shared<std::string>();
  AddConfigOption(app, *o);
  app.add_option("--map", o->map, "Map file (.cmap) from run --save-map or merge")->required();
  app.add_option("--min-weight", o->mesh.min_weight, "Mesh only voxels with at least this weight")->capture_default_str();
  app.add_option("--mesh-min-confidence", o->mesh.min_confidence, "Mesh only voxels with at least this confidence")
      ->capture_default_str();
  app.add_option("--confidence-min", o->mesh.confidence_min, "VIBGYOR scale: violet at this confidence")->capture_default_str();
  app.add_option("--confidence-max", o->mesh.confidence_max, "VIBGYOR scale: red at this confidence")->capture_default_str();
  app.add_option("--render-width", o->render_width, "Width of top.png and side.png, pixels")->capture_default_str();
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    const nlohmann::json m = MeshMap(*o, *out);
    // view.html only where it was written: a build without the viewer warns and writes none.
    spdlog::info("{} blocks: {} triangles, {} surface voxels; wrote {}/mesh.ply, surface_voxels.ply, top.png, side.png, "
                 "{}config.yaml, metrics.json",
                 m["blocks"].get<std::size_t>(), m["mesh_triangles"].get<std::size_t>(), m["surface_voxels"].get<std::size_t>(),
                 *out, std::filesystem::is_regular_file(*out + "/view.html") ? "view.html, " : "");
  };
}

std::function<void()> SetupInfo(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  app.add_option("--map", *path, "Map file (.cmap)")->required();
  return [path] { std::printf("%s\n", MapInfo(*path).dump(2).c_str()); };
}

std::function<void()> SetupMerge(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  app.add_option("maps", *inputs, "Two map files of one world frame: the second is fused into the first")
      ->required()
      ->expected(2);
  app.add_option("--out", *out, "Merged map file to write")->required();
  return [inputs, out] { std::printf("%s\n", MergeMaps((*inputs)[0], (*inputs)[1], *out).dump(2).c_str()); };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(mesh, "mesh", "Re-mesh and re-render a saved map with other thresholds", SetupMesh);
CONFMAP_REGISTER_COMMAND(info, "info", "Blocks, extent, memory, options and confidence histogram of a map file, as JSON",
                         SetupInfo);
CONFMAP_REGISTER_COMMAND(merge, "merge", "Fuse two maps of one world frame (two dives) into one map file", SetupMerge);

}  // namespace confmap::cli
