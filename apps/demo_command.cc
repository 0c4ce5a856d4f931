// confmap demo: simulate a tank lap, map it with confidence, and say how good the map is.
#include <cstdio>
#include <memory>

#include "apps/command.h"
#include "confmap/viz/viewer_script.h"
#include "confmap/jobs/demo.h"

namespace confmap::cli {


namespace {

std::function<void()> SetupDemo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  auto out = std::make_shared<std::string>("confmap_demo");
  app.add_option("--out", *out, "Output folder (the simulated data set goes to OUT/dataset)")->capture_default_str();
  app.add_option("--frames", o->simulator.trajectory.frames, "Frames of the tank lap")->capture_default_str();
  app.add_option("--turbidity", o->simulator.image.turbidity, "Water attenuation beta, 1/m")->capture_default_str();
  app.add_option("--seed", o->simulator.seed, "Seed of textures and noise")->capture_default_str();
  o->run.preset = AddPresetAndConfigOptions(app, o->run, o->run.mapper);
  AddMapperOptions(app, o->run.mapper);
  return [o, out] {
    sim::Validate(o->simulator);
    const DemoSummary s = RunDemo(*o, *out);
    const auto& m = s.metrics;
    std::printf("\nconfmap demo: %d frames of a simulated %.0f m test tank (turbidity %.2f/m)\n", m["frames"].get<int>(),
                o->simulator.tank.length, o->simulator.image.turbidity);
    std::printf("  time:         simulate %.1f s, map %.1f s (%.2f frames/s)\n", s.simulate_s, s.run_s, m["fps"].get<double>());
    std::printf("  stage ms:     stereo %.0f, confidence %.1f, integration %.1f per frame; mesh %.0f\n",
                m["stage_ms"]["stereo"].get<double>(), m["stage_ms"]["confidence"].get<double>(),
                m["stage_ms"]["integration"].get<double>(), m["stage_ms"]["mesh"].get<double>());
    if (m.contains("map_confidence_auc") && m["accuracy_mean_m"].is_number())
      std::printf("  accuracy:     %.1f mm mean, %.1f mm RMSE against the ground-truth mesh\n"
                  "  completeness: %.3f of the seen surface within %.0f mm\n"
                  "  confidence:   map AUC %.4f (optimal %.4f, random %.4f; lower is better)\n",
                  1e3 * m["accuracy_mean_m"].get<double>(), 1e3 * m["accuracy_rmse_m"].get<double>(),
                  m["completeness"].get<double>(), 1e3 * m["completeness_tolerance_m"].get<double>(),
                  m["map_confidence_auc"].get<double>(), m["map_confidence_auc_optimal"].get<double>(),
                  m["map_confidence_auc_random"].get<double>());
    std::printf("  mean surface-voxel confidence by region:\n");
    for (const auto& [region, mean] : s.confidence)
      std::printf("    %-14s %.3f  (%zu voxels)\n", region.c_str(), mean, s.voxels.at(region));
    if (ViewerAvailable()) std::printf("  open in a browser: %s/view.html\n", out->c_str());
    std::printf("  pictures:     %s/top.png %s/side.png\n  map:          %s/mesh.ply %s/mesh.glb %s/surface_voxels.ply\n",
                out->c_str(), out->c_str(), out->c_str(), out->c_str(), out->c_str());
    std::printf("  metrics:      %s/metrics.json (config: %s/config.yaml)\n", out->c_str(), out->c_str());
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(demo, "demo", "Simulate a tank lap, map it with confidence and summarise the map", SetupDemo);

}  // namespace confmap::cli
