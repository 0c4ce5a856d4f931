// confmap eval-mesh: accuracy and completeness of a mesh against a ground-truth mesh.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "confmap/core/error.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/io/ply.h"

namespace confmap::cli {
namespace {

std::function<void()> SetupEvalMesh(CLI::App& app) {
  struct Args {
    std::string mesh, gt;
    double tolerance = 0.05, spacing = 0.02;
  };
  auto a = std::make_shared<Args>();
  app.add_option("--mesh", a->mesh, "Reconstructed mesh (PLY)")->required();
  app.add_option("--gt", a->gt, "Ground-truth mesh (PLY)")->required();
  app.add_option("--tolerance", a->tolerance, "Completeness tolerance, metres")->capture_default_str();
  app.add_option("--sample-spacing", a->spacing, "Spacing of ground-truth surface samples, metres")->capture_default_str();
  return [a] {
    if (!(a->tolerance > 0 && a->tolerance <= kMaxEvaluationDistance))
      Fail("--tolerance: must be more than 0 and at most {} m, got {}", kMaxEvaluationDistance, a->tolerance);
    if (!(a->spacing > 0)) Fail("--sample-spacing: must be positive, got {}", a->spacing);
    const Mesh mesh = ReadPlyMesh(a->mesh);
    const Mesh truth = ReadPlyMesh(a->gt);
    if (truth.triangles.empty()) Fail("{}: ground truth has no faces", a->gt);
    MeshAccuracy r;
    try {
      r = EvaluateMesh(mesh, truth, a->tolerance, a->spacing);
    } catch (const Error& e) {  // the evaluation's bounds, told with the files they are about
      Fail("{} against {}: {}", a->mesh, a->gt, e.what());
    }
    const nlohmann::json out = {{"accuracy_mean_m", r.mean},  {"accuracy_rmse_m", r.rmse},
                                {"accuracy_p90_m", r.p90},    {"completeness", r.completeness},
                                {"tolerance_m", r.tolerance}, {"vertices", r.vertices},
                                {"truth_samples", r.truth_samples}};
    std::printf("%s\n", out.dump(2).c_str());
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(eval_mesh, "eval-mesh", "Accuracy and completeness of a mesh against ground truth", SetupEvalMesh);

}  // namespace confmap::cli
