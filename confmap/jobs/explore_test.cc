#include "confmap/jobs/explore.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "confmap/pipeline/mapper.h"
#include "confmap/plan/confidence_model.h"
#include "confmap/stereo/calibration.h"
#include "tests/support/real_data.h"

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
  const std::string a = ::testing::TempDir() + "/explore_a", b = ::testing::TempDir() + "/explore_b";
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
  const std::string out = ::testing::TempDir() + "/explore_lap";
  const nlohmann::json m = Explore(ShortDive(ExplorePlanner::kLap), out);
  EXPECT_EQ(m["decisions"].get<int>(), 0);
  EXPECT_NEAR(m["path_length_m"].get<double>(), 3.0, 0.25);
  EXPECT_EQ(m["explore"]["planner"], "lap");
}

// The planner's confidence model on real frames (EuRoC V1_01, the Mapper's default stereo): learnt
// from the first 20 pairs as a robot would learn it while it maps, it predicts the pixel
// confidence of the next 20 from their range and incidence better than the prior it starts from
// (given its best confidence from the same 20, as FitBest gives it from the map).
TEST(Explore, RealEurocConfidenceLearntFromTheFirstFramesPredictsTheLaterOnes) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains/voxblox_euroc_camchain.yaml");
  CONFMAP_REQUIRE_REAL_DATA("euroc_v1_01_first40/mav0/cam0/data.csv");
  const std::string root = testing::RealDataPath("euroc_v1_01_first40/mav0/");
  const std::vector<std::string> names = testing::EurocImageNames(root + "cam0/");
  ASSERT_EQ(names.size(), 40u);
  const StereoCalibration calibration =
      LoadStereoCalibration(testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml"));
  MapperOptions options;
  options.threads = 2;
  Mapper mapper(options, calibration, cv::Size(752, 480));
  StereoConfidenceModel model;
  std::vector<float> seen;
  double learnt = 0, prior = 0;
  std::size_t held_out = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const cv::Mat left = cv::imread(root + "cam0/data/" + names[i], cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(root + "cam1/data/" + names[i], cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty() || right.empty()) << names[i];
    mapper.Integrate(left, right, Transform::Identity());  // the poses do not matter to the frames' pixels
    const StereoFrame& frame = mapper.last_stereo();
    if (i < 20) {
      model.Observe(frame.depth, frame.confidence, mapper.camera());
      ForEachSurfacePixel(frame.depth, frame.confidence, mapper.camera(), [&](float, float, float c) { seen.push_back(c); });
      continue;
    }
    if (i == 20) {
      std::nth_element(seen.begin(), seen.begin() + seen.size() * 9 / 10, seen.end());
      model.best = seen[seen.size() * 9 / 10];
    }
    ForEachSurfacePixel(frame.depth, frame.confidence, mapper.camera(), [&](float range, float cos_incidence, float c) {
      learnt += std::abs(model.Predict(range, cos_incidence) - c);
      prior += std::abs(model.Prior(range, cos_incidence) - c);
      ++held_out;
    });
  }
  ASSERT_GT(held_out, 10000u);
  learnt /= held_out;
  prior /= held_out;
  std::printf("EuRoC V1_01 frames 20-39 (%zu pixels): mean |error| learnt %.3f, prior %.3f (best %.2f)\n", held_out,
              learnt, prior, model.best);
  EXPECT_LT(learnt, 0.5 * prior);
}

}  // namespace
}  // namespace confmap
