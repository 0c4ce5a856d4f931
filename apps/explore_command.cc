// confmap explore: an inspection dive in the simulator, planned closed-loop on the map
// (docs/planner.md): plan the next view, fly there, render, map, plan again until the budget.
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/jobs/explore.h"

namespace confmap::cli {
namespace {

// A seed as a whole number in [0, 2^63 - 1]: anything else (a sign, a fraction, digits past the
// largest) is refused rather than clamped.
int64_t ParseSeed(const std::string& text, const char* flag) {
  const bool digits = !text.empty() && text.size() <= 19 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  errno = 0;
  const unsigned long long value = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
  if (!digits || errno != 0 || value > static_cast<unsigned long long>(INT64_MAX))
    Fail("{}: must be a whole number from 0 to {}, got '{}'", flag, INT64_MAX, text);
  return static_cast<int64_t>(value);
}

std::function<void()> SetupExplore(CLI::App& app) {
  auto o = std::make_shared<ExploreOptions>();
  auto out = std::make_shared<std::string>();
  o->run.preset = AddPresetAndConfigOptions(app, *o, o->run.mapper);
  AddEnumOption(app, "--scene", o->simulator.scene, "World to explore");
  app.add_option("--budget-m", o->budget_m, "Metres of path to fly")->capture_default_str();
  AddEnumOption(app, "--planner", o->planner_kind,
                "confidence: frontiers and low-confidence surface; frontier: the same without the confidence term; "
                "lap: the simulator's lap cut to the budget");
  // One seed for both: the world's and the planner's (CLI11 converts after `each` callbacks, so the
  // value is parsed here, whole, rather than read back from the simulator's field).
  app.add_option_function<std::string>(
         "--seed",
         [o](const std::string& text) {
           const int64_t seed = ParseSeed(text, "--seed");
           o->simulator.seed = seed;
           o->planner.seed = static_cast<uint64_t>(seed);
         },
         "Seed of the world's textures and noise, and of the planner's samples (0 to 2^63 - 1)")
      ->default_str(std::to_string(o->simulator.seed));
  app.add_option("--frame-spacing", o->frame_spacing_m, "Metres flown between frames")->capture_default_str();
  app.add_option("--robot-radius", o->planner.path.robot_radius, "Metres every path keeps from surfaces")
      ->capture_default_str();
  app.add_option("--candidates", o->planner.candidates, "Views sampled per decision")->capture_default_str();
  app.add_option("--width", o->simulator.camera.width, "Image width, pixels")->capture_default_str();
  app.add_option("--height", o->simulator.camera.height, "Image height, pixels")->capture_default_str();
  app.add_option("--turbidity", o->simulator.image.turbidity, "Attenuation coefficient beta, 1/m")->capture_default_str();
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    const nlohmann::json m = Explore(*o, *out);
    std::printf("explore (%s): %.1f m flown, %lld frames, completeness %.3f, observed surface %.3f, low-confidence "
                "share %.3f, mean surface confidence %.3f, min clearance %.3f m, %.0f ms planning a view\n",
                m["explore"]["planner"].get<std::string>().c_str(), m["path_length_m"].get<double>(),
                static_cast<long long>(m["frames"].get<int64_t>()), m.value("completeness", 0.0),
                m["observed_surface_share"].get<double>(), m["low_confidence_share"].get<double>(),
                m["mean_surface_confidence"].get<double>(), m["min_clearance_m"].get<double>(),
                m["planning_ms_per_view"].get<double>());
    spdlog::info("wrote {0}/plan.json {0}/trajectory.txt {0}/ground_truth_mesh.ply and the run's files", *out);
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(explore, "explore",
                         "Explore the simulator's world closed-loop: plan a view on the map, fly, map, replan",
                         SetupExplore);

}  // namespace confmap::cli
