// confmap view: writes view.html (docs/viewer.md) for results that already exist, a run's output
// folder or a map file, so older runs and maps open in the browser viewer too.
#include <filesystem>
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/jobs/view_outputs.h"
#include "confmap/viz/viewer_script.h"

namespace confmap::cli {
namespace {

struct ViewArguments {
  std::string folder, map, out;
  MeshOptions mesh = StereoMeshDefaults();
};

std::function<void()> SetupView(CLI::App& app) {
  auto a = std::make_shared<ViewArguments>();
  app.add_option("folder", a->folder, "A run's output folder (mesh.ply, surface_voxels.ply, metrics.json …): "
                                      "view.html is written into it");
  app.add_option("--map", a->map, "Map file (.cmap) to view instead of a folder; needs --out");
  app.add_option("--out", a->out, "Folder for view.html (with --map)");
  app.add_option("--min-weight", a->mesh.min_weight, "With --map: mesh only voxels with at least this weight")
      ->capture_default_str();
  app.add_option("--mesh-min-confidence", a->mesh.min_confidence,
                 "With --map: mesh only voxels with at least this confidence")
      ->capture_default_str();
  app.add_option("--confidence-min", a->mesh.confidence_min, "With --map: VIBGYOR scale, violet at this confidence")
      ->capture_default_str();
  app.add_option("--confidence-max", a->mesh.confidence_max, "With --map: VIBGYOR scale, red at this confidence")
      ->capture_default_str();
  return [a] {
    if (a->folder.empty() == a->map.empty()) Fail("view: give a run's folder or --map M.cmap --out DIR, not both");
    if (!a->map.empty() && a->out.empty()) Fail("--out: a folder for view.html is required with --map");
    a->mesh.Validate("view");
    const std::string out = a->map.empty() ? a->folder : a->out;
    const ViewData view = a->map.empty() ? ViewOfRunFolder(a->folder) : ViewOfMapFile(a->map, a->mesh);
    if (!ViewerAvailable()) Fail("view: {}", kNoViewerReason);
    EnsureDirectory(out);
    WriteView(out, view);
    spdlog::info("wrote {}/view.html: {} triangles, {} surface voxels; open it in a browser", out,
                 view.mesh.triangles.size(), view.voxels.points.size());
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(view, "view", "Write view.html, the browser viewer, for a run's folder or a map file",
                         SetupView);

}  // namespace confmap::cli
