// `confmap explore`: the closed loop of an inspection dive in the simulator. Plan the next view on
// the map so far (plan/), fly the path there at a frame every frame_spacing metres, render, map,
// plan again, until the path budget is spent; then write the run's folder as `confmap run` does
// from the frames flown, with the figures of the exploration.
// Owns: the loop, the lap control, and the exploration's figures (plan.json, the extra metrics).
// Does not own: planning (plan/), mapping (pipeline/), rendering (sim/).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "confmap/jobs/dataset_run.h"
#include "confmap/plan/view_planner.h"
#include "confmap/sim/simulator.h"

namespace confmap {

enum class ExplorePlanner {
  kConfidence,  // frontiers and low-confidence surface
  kFrontier,    // the same planner with its confidence term off: the control
  kLap,         // the simulator's own lap, cut to the budget
};
template <>
struct EnumNames<ExplorePlanner> {
  static const std::vector<std::pair<ExplorePlanner, std::string>>& Get();
};

// The longest dive explore flies, metres (budget_m): at the default frame spacing 25,000 frames.
inline constexpr double kMaxExploreBudgetM = 5000.0;

struct ExploreOptions {
  sim::SimulatorOptions simulator;  // scene, seed, camera, water; its trajectory is the lap and the start
  RunOptions run;                   // mapper options (the ESDF is always on), evaluation
  ViewPlannerOptions planner;
  ExplorePlanner planner_kind = ExplorePlanner::kConfidence;
  double budget_m = 50.0;         // metres of path to fly; at most kMaxExploreBudgetM
  double frame_spacing_m = 0.2;   // metres flown between frames
  double max_turn_deg = 20.0;     // heading change per frame
  int warmup_frames = 12;         // a turn on the spot at the start, 360° over these frames
  int max_failed_decisions = 8;   // decisions in a row with no reachable view end the dive

  void Validate() const;
};

template <class V>
void VisitFields(V& v, ExploreOptions& o) {
  v("simulator", o.simulator);
  v("run", o.run);
  v("planner", o.planner);
  v("planner_kind", o.planner_kind);
  v("budget_m", o.budget_m);
  v("frame_spacing_m", o.frame_spacing_m);
  v("max_turn_deg", o.max_turn_deg);
  v("warmup_frames", o.warmup_frames);
  v("max_failed_decisions", o.max_failed_decisions);
}

// Runs the dive into `out_dir` and returns its metrics (metrics.json).
nlohmann::json Explore(const ExploreOptions& options, const std::string& out_dir);

}  // namespace confmap
