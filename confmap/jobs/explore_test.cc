#include "confmap/jobs/explore.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace confmap {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A short dive on small frames: a few decisions, seconds to run.
ExploreOptions ShortDive(ExplorePlanner kind) {
  ExploreOptions o;
  o.simulator.scene = sim::SceneKind::kTank;
  o.simulator.seed = 3;
  o.simulator.camera.width = 160;
  o.simulator.camera.height = 120;
  o.planner.seed = 3;
  o.planner.candidates = 24;
  o.planner_kind = kind;
  o.budget_m = 3.0;
  o.warmup_frames = 6;
  o.run.render_width = 200;
  return o;
}

TEST(Explore, TheSameSeedFliesTheSameDiveAndKeepsClearOfTheTruth) {
  const std::string a = testing::TempDir() + "/explore_a", b = testing::TempDir() + "/explore_b";
  const ExploreOptions options = ShortDive(ExplorePlanner::kConfidence);
  const nlohmann::json ma = Explore(options, a);
  const nlohmann::json mb = Explore(options, b);
  EXPECT_EQ(Read(a + "/trajectory.txt"), Read(b + "/trajectory.txt"));
  EXPECT_EQ(ma["decisions"], mb["decisions"]);
  EXPECT_GT(ma["decisions"].get<int>(), 1);
  EXPECT_NEAR(ma["path_length_m"].get<double>(), 3.0, 0.25);
  // Checked against the simulator's mesh, not the map: the robot kept its radius.
  EXPECT_GE(ma["min_clearance_m"].get<double>(), options.planner.path.robot_radius - 0.05);
  for (const char* f : {"plan.json", "ground_truth_mesh.ply", "mesh.ply", "surface_voxels.ply", "metrics.json"})
    EXPECT_TRUE(std::filesystem::exists(a + "/" + f)) << f;
  const nlohmann::json plan = nlohmann::json::parse(Read(a + "/plan.json"));
  ASSERT_FALSE(plan["decisions"].empty());
  EXPECT_TRUE(plan["decisions"][0].contains("chosen"));
  EXPECT_GT(plan["decisions"][0]["candidates"].size(), 0u);
}

TEST(Explore, TheLapControlFliesTheSimulatorsLapCutToTheBudget) {
  const std::string out = testing::TempDir() + "/explore_lap";
  const nlohmann::json m = Explore(ShortDive(ExplorePlanner::kLap), out);
  EXPECT_EQ(m["decisions"].get<int>(), 0);
  EXPECT_NEAR(m["path_length_m"].get<double>(), 3.0, 0.25);
  EXPECT_EQ(m["explore"]["planner"], "lap");
}

}  // namespace
}  // namespace confmap
