#include "confmap/plan/view_planner.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

namespace confmap {
namespace {

constexpr float kVoxel = 0.1f;
constexpr float kTruncation = 0.3f;

// Distance from a point inside the room [−3, 3] × [−2, 2] × [−1, 1] to its nearest wall, floor or
// ceiling (positive in the room).
float RoomDistance(const Eigen::Vector3f& p) {
  const Eigen::Vector3f half(3.0f, 2.0f, 1.0f);
  return (half - p.cwiseAbs()).minCoeff();
}

// The room's TSDF and ESDF from its exact field. `seen(p)` says which voxels the map has observed;
// a surface voxel's confidence is `confidence(p)`.
struct RoomMap {
  TsdfLayer tsdf{GridGeometry(kVoxel, 8)};
  EsdfLayer esdf{GridGeometry(kVoxel, 8)};

  RoomMap(const std::function<bool(const Eigen::Vector3f&)>& seen,
          const std::function<float(const Eigen::Vector3f&)>& confidence) {
    const GridGeometry& g = tsdf.geometry();
    for (int64_t z = -12; z < 12; ++z)
      for (int64_t y = -22; y < 22; ++y)
        for (int64_t x = -32; x < 32; ++x) {
          const GlobalVoxelIndex v{x, y, z};
          const Eigen::Vector3f c = g.VoxelCenter(v);
          if (!seen(c)) continue;
          const float d = RoomDistance(c);
          tsdf.Allocate(g.BlockOf(v));
          esdf.Allocate(g.BlockOf(v));
          TsdfVoxel* t = tsdf.FindVoxel(v);
          t->distance = std::clamp(d, -kTruncation, kTruncation);
          t->weight = 1.0f;
          t->confidence = confidence(c);
          t->observations = 1;
          EsdfVoxel* e = esdf.FindVoxel(v);
          e->distance = d;
          e->flags = EsdfVoxel::kObserved | (d < 0 ? EsdfVoxel::kInside : 0);
        }
  }
};

PinholeCamera Camera() { return {200, 200, 160, 120, 320, 240}; }

ViewPlannerOptions Options() {
  ViewPlannerOptions o;
  o.path.robot_radius = 0.3f;
  o.max_range = 6.0f;
  return o;
}

float Everywhere(const Eigen::Vector3f&) { return 0.9f; }

TEST(ViewPlanner, PrefersTheUnseenEndOfTheRoomOverTheSeenOne) {
  // The map has seen everything but the room's −x end (x < −1.5, walls and free space alike).
  const RoomMap map([](const Eigen::Vector3f& p) { return p.x() > -1.5f; }, Everywhere);
  const ViewPlanner planner(map.tsdf, map.esdf, Camera(), Options());
  const Eigen::Vector3f here(0, 0, 0);
  const ViewScore to_seen = planner.Score(planner.CameraPose(here, 0.0f), here);
  const ViewScore to_unseen = planner.Score(planner.CameraPose(here, static_cast<float>(M_PI)), here);
  EXPECT_EQ(to_seen.frontier, 0.0f);
  EXPECT_GT(to_unseen.frontier, 0.6f);  // the rest meet the seen floor first
  EXPECT_GT(to_unseen.utility, to_seen.utility + 0.5f);
  // Asked for the next view, it picks one looking into the unseen end, reachable with clearance.
  const ViewDecision found = planner.Next(here);
  ASSERT_TRUE(found.found);
  const ViewDecision* next = &found;
  EXPECT_GT(next->chosen.frontier, 0.5f);
  EXPECT_LT(next->chosen.T_world_cam.linear().col(2).x(), 0.0);  // looking towards −x
  EXPECT_TRUE(next->path.found);
  EXPECT_GE(next->path.min_clearance, 0.3f);
  EXPECT_GT(next->candidates.size(), 10u);
}

TEST(ViewPlanner, PrefersALowConfidenceWallOnlyWithTheConfidenceTermOn) {
  // Everything seen; the +x wall with confidence 0.2, the rest with 0.9.
  const RoomMap map([](const Eigen::Vector3f&) { return true; },
                    [](const Eigen::Vector3f& p) { return p.x() > 2.5f ? 0.2f : 0.9f; });
  StereoConfidenceModel model;
  model.best = 0.9f;
  const Eigen::Vector3f here(0, 0, 0);
  const ViewPlanner confidence(map.tsdf, map.esdf, Camera(), Options(), model);
  const ViewScore low = confidence.Score(confidence.CameraPose(here, 0.0f), here);
  const ViewScore high = confidence.Score(confidence.CameraPose(here, static_cast<float>(M_PI)), here);
  EXPECT_GT(low.confidence_gain, 0.1f);
  EXPECT_LT(high.confidence_gain, 0.02f);
  EXPECT_GT(low.utility, high.utility + 0.3f);
  // Control: the frontier planner (confidence term off) sees no difference between the two.
  ViewPlannerOptions off = Options();
  off.confidence_weight = 0.0f;
  const ViewPlanner frontier(map.tsdf, map.esdf, Camera(), off, model);
  EXPECT_NEAR(frontier.Score(frontier.CameraPose(here, 0.0f), here).utility,
              frontier.Score(frontier.CameraPose(here, static_cast<float>(M_PI)), here).utility, 1e-6f);
}

TEST(ViewPlanner, TheModelFavoursNearAndHeadOnViewsAndLearnsItsBestFromTheMap) {
  StereoConfidenceModel model;
  EXPECT_GT(model.Predict(1.0f, 1.0f), model.Predict(4.0f, 1.0f));
  EXPECT_GT(model.Predict(2.0f, 1.0f), model.Predict(2.0f, 0.5f));
  EXPECT_EQ(model.Predict(7.0f, 1.0f), 0.0f);
  const RoomMap map([](const Eigen::Vector3f&) { return true; }, [](const Eigen::Vector3f&) { return 0.6f; });
  model.FitBest(map.tsdf, 1e-4f);
  EXPECT_FLOAT_EQ(model.best, 0.6f);
}

TEST(ViewPlanner, SpaceAViewHasLookedThroughIsNoFrontier) {
  // The −x end unobserved, as open water is however often a stereo camera looks at it.
  const RoomMap map([](const Eigen::Vector3f& p) { return p.x() > -1.5f; }, Everywhere);
  const Eigen::Vector3f here(0, 0, 0);
  ViewedSpaceOptions o;
  o.range = 6.0f;
  ViewedSpace viewed(o);
  const ViewPlanner before(map.tsdf, map.esdf, Camera(), Options(), {}, &viewed);
  viewed.AddView(Camera(), before.CameraPose(here, static_cast<float>(M_PI)), map.tsdf, 1e-4f);
  EXPECT_GT(viewed.cells(), 100u);
  const ViewPlanner after(map.tsdf, map.esdf, Camera(), Options(), {}, &viewed);
  EXPECT_EQ(after.Score(after.CameraPose(here, static_cast<float>(M_PI)), here).frontier, 0.0f);
  // Control: without the record the same view still looks into the unseen.
  const ViewPlanner unrecorded(map.tsdf, map.esdf, Camera(), Options());
  EXPECT_GT(unrecorded.Score(unrecorded.CameraPose(here, static_cast<float>(M_PI)), here).frontier, 0.6f);
  // A view stops at the surfaces the map knows: nothing behind the +x wall is marked.
  viewed.AddView(Camera(), before.CameraPose(here, 0.0f), map.tsdf, 1e-4f);
  EXPECT_TRUE(viewed.Viewed({2.0f, 0.0f, -0.3f}));
  EXPECT_FALSE(viewed.Viewed({3.6f, 0.0f, -0.3f}));
}

TEST(ViewPlanner, TheSameSeedGivesTheSameDecision) {
  const RoomMap map([](const Eigen::Vector3f& p) { return p.x() > -1.5f; }, Everywhere);
  const ViewPlanner planner(map.tsdf, map.esdf, Camera(), Options());
  const auto a = planner.Next({0, 0, 0}, 3), b = planner.Next({0, 0, 0}, 3), c = planner.Next({0, 0, 0}, 4);
  ASSERT_TRUE(a.found && b.found && c.found);
  EXPECT_TRUE(a.chosen.T_world_cam.isApprox(b.chosen.T_world_cam));
  EXPECT_EQ(a.candidates.size(), b.candidates.size());
  EXPECT_FALSE(a.chosen.T_world_cam.isApprox(c.chosen.T_world_cam)) << "another decision samples anew";
}

}  // namespace
}  // namespace confmap
