#include "confmap/plan/path_planner.h"

#include <functional>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

constexpr float kVoxel = 0.05f;

// Signed distance to an axis-aligned box (negative inside).
float BoxDistance(const Eigen::Vector3f& p, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const Eigen::Vector3f c = 0.5f * (lo + hi), half = 0.5f * (hi - lo);
  const Eigen::Vector3f q = (p - c).cwiseAbs() - half;
  return q.cwiseMax(0.0f).norm() + std::min(q.maxCoeff(), 0.0f);
}

using Sdf = std::function<float(const Eigen::Vector3f&)>;

// A wall across x = 1 … 1.2 with a slot `gap` metres wide around y = 0, the walls reaching past
// the observed region on every side, so the slot is the only way from x < 1 to x > 1.2.
Sdf SlotWorld(float gap) {
  return [gap](const Eigen::Vector3f& p) {
    return std::min(BoxDistance(p, {1.0f, -9.0f, -9.0f}, {1.2f, -0.5f * gap, 9.0f}),
                    BoxDistance(p, {1.0f, 0.5f * gap, -9.0f}, {1.2f, 9.0f, 9.0f}));
  };
}

// An ESDF holding the exact field at every voxel centre of [lo, hi] (observed), nothing elsewhere.
EsdfLayer AnalyticEsdf(const Sdf& sdf, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  EsdfLayer esdf(GridGeometry(kVoxel, 8));
  const GridGeometry& g = esdf.geometry();
  const GlobalVoxelIndex a = g.VoxelOf(lo), b = g.VoxelOf(hi);
  for (int64_t z = a.z; z <= b.z; ++z)
    for (int64_t y = a.y; y <= b.y; ++y)
      for (int64_t x = a.x; x <= b.x; ++x) {
        const GlobalVoxelIndex v{x, y, z};
        esdf.Allocate(g.BlockOf(v));
        EsdfVoxel* voxel = esdf.FindVoxel(v);
        voxel->distance = sdf(g.VoxelCenter(v));
        voxel->flags = EsdfVoxel::kObserved | (voxel->distance < 0 ? EsdfVoxel::kInside : 0);
      }
  return esdf;
}

// The least true distance along the path, sampled every centimetre.
float LeastTrueClearance(const PlannedPath& path, const Sdf& sdf) {
  float least = 1e9f;
  for (std::size_t i = 1; i < path.points.size(); ++i) {
    const Eigen::Vector3f a = path.points[i - 1], b = path.points[i];
    const int n = std::max(1, static_cast<int>((b - a).norm() / 0.01f));
    for (int k = 0; k <= n; ++k) least = std::min(least, sdf(a + (b - a) * (float(k) / n)));
  }
  return least;
}

const Eigen::Vector3f kLo(-0.5f, -1.0f, -0.4f), kHi(2.7f, 1.0f, 0.4f);
const Eigen::Vector3f kStart(0.0f, 0.6f, 0.0f), kGoal(2.2f, -0.6f, 0.0f);

TEST(PathPlanner, PassesAWideEnoughSlotKeepingTheClearanceAlongEverySegment) {
  const Sdf world = SlotWorld(1.0f);
  const EsdfLayer esdf = AnalyticEsdf(world, kLo, kHi);
  PathPlannerOptions options;
  options.robot_radius = 0.3f;
  const PlannedPath path = PathPlanner(esdf, options).Plan(kStart, kGoal);
  ASSERT_TRUE(path.found);
  EXPECT_EQ(path.points.front(), kStart);
  EXPECT_EQ(path.points.back(), kGoal);
  // Checked against the world itself, between the path's points as well as at them.
  EXPECT_GE(LeastTrueClearance(path, world), 0.3f);
  EXPECT_GE(path.min_clearance, 0.3f);
  // Through the slot: somewhere in the wall's thickness, within the slot's free middle.
  bool through = false;
  for (std::size_t i = 1; i < path.points.size(); ++i) {
    const Eigen::Vector3f a = path.points[i - 1], b = path.points[i];
    if ((a.x() - 1.1f) * (b.x() - 1.1f) > 0) continue;
    const Eigen::Vector3f cross = a + (b - a) * ((1.1f - a.x()) / (b.x() - a.x()));
    through = std::abs(cross.y()) <= 0.2f + 1e-3f;
  }
  EXPECT_TRUE(through);
  // Shortcut smoothing: a handful of segments, not one per voxel, and close to the shortest way.
  EXPECT_LE(path.points.size(), 6u);
  EXPECT_LT(path.length, 1.15f * ((kStart - Eigen::Vector3f(1.1f, 0.2f, 0)).norm() +
                                  (Eigen::Vector3f(1.1f, 0.2f, 0) - kGoal).norm()));
}

TEST(PathPlanner, GoalsOffTheLatticeAreReachedThroughTheSlotToo) {
  // A goal's voxel lies on the search's lattice (every second voxel from the start's) one time in
  // eight; every other goal must be reached by the same checked way, not by a straight line.
  const Sdf world = SlotWorld(1.0f);
  const EsdfLayer esdf = AnalyticEsdf(world, kLo, kHi);
  PathPlannerOptions options;
  options.robot_radius = 0.3f;
  const PathPlanner planner(esdf, options);
  for (int parity = 0; parity < 8; ++parity) {
    // Straight across from the start, behind the wall: the way is through the slot.
    const Eigen::Vector3f goal =
        Eigen::Vector3f(2.2f, 0.6f, 0.0f) + kVoxel * Eigen::Vector3f(parity & 1, (parity >> 1) & 1, (parity >> 2) & 1);
    const PlannedPath path = planner.Plan(kStart, goal);
    ASSERT_TRUE(path.found) << parity;
    EXPECT_EQ(path.points.back(), goal) << parity;
    EXPECT_GE(LeastTrueClearance(path, world), 0.3f) << parity;
    for (std::size_t i = 1; i < path.points.size(); ++i)
      EXPECT_TRUE(planner.SegmentFree(path.points[i - 1], path.points[i], nullptr, &kStart)) << parity << " " << i;
  }
}

TEST(PathPlanner, RefusesASlotNarrowerThanTheRobotAndPassesItWhenTheRobotIsSmaller) {
  const Sdf world = SlotWorld(0.5f);
  const EsdfLayer esdf = AnalyticEsdf(world, kLo, kHi);
  PathPlannerOptions wide;
  wide.robot_radius = 0.3f;  // needs 0.6 m
  const PlannedPath refused = PathPlanner(esdf, wide).Plan(kStart, kGoal);
  EXPECT_FALSE(refused.found);
  EXPECT_GT(refused.expansions, 1000) << "it searched the whole free side before giving up";
  // The clearance is a lower bound (up to a voxel's half diagonal under the truth), so a robot
  // passes a slot with that much to spare: 0.15 m needs 0.3 m of the 0.5.
  PathPlannerOptions narrow;
  narrow.robot_radius = 0.15f;
  const PlannedPath passed = PathPlanner(esdf, narrow).Plan(kStart, kGoal);
  ASSERT_TRUE(passed.found);
  EXPECT_GE(LeastTrueClearance(passed, world), 0.15f);
}

TEST(PathPlanner, DistancesReachWhatAPathReachesAtItsLength) {
  const EsdfLayer esdf = AnalyticEsdf(SlotWorld(0.5f), kLo, kHi);
  PathPlannerOptions options;
  options.robot_radius = 0.3f;  // the slot is too narrow: the far side is out of reach
  const PathPlanner planner(esdf, options);
  const PathPlanner::Reach reach = planner.Distances(kStart, 10.0f);
  const GridGeometry& g = esdf.geometry();
  const Eigen::Vector3f near(0.0f, -0.6f, 0.0f);
  const float way = reach.At(g, near);
  ASSERT_FALSE(std::isnan(way));
  const float straight = (near - kStart).norm();
  EXPECT_GE(way, straight - 2 * kVoxel);  // to the lattice node nearest `near`
  EXPECT_LE(way, 1.1f * straight + 2 * kVoxel);
  EXPECT_TRUE(std::isnan(reach.At(g, kGoal)));
  // A shorter reach stops short of the near point: max_cost bounds the search.
  EXPECT_TRUE(std::isnan(planner.Distances(kStart, 0.5f).At(g, near)));
}

TEST(PathPlanner, UnknownSpaceIsAnObstacleUnlessToldOtherwise) {
  const Sdf world = SlotWorld(0.5f);
  const EsdfLayer esdf = AnalyticEsdf(world, kLo, kHi);
  PathPlannerOptions options;
  options.robot_radius = 0.3f;
  const PathPlanner planner(esdf, options);
  EXPECT_EQ(planner.Clearance({0.0f, 0.0f, 3.0f}), -std::numeric_limits<float>::infinity());
  // A lower bound: at most the true distance, and at most a voxel's diagonal below it.
  const Eigen::Vector3f p(0.0f, 0.0f, 0.0f);
  EXPECT_LE(planner.Clearance(p), world(p));
  EXPECT_GE(planner.Clearance(p), world(p) - std::sqrt(3.0f) * kVoxel);
  // Over the top through unobserved space: only when unknown counts as free.
  options.unknown_is_free = true;
  const PlannedPath over = PathPlanner(esdf, options).Plan(kStart, kGoal);
  ASSERT_TRUE(over.found);
  bool left_the_map = false;
  for (const auto& p : over.points) left_the_map |= std::abs(p.z()) > 0.4f || std::abs(p.y()) > 1.0f;
  EXPECT_TRUE(left_the_map);
}

TEST(PathPlanner, TheRobotLeavesTheBlindSpotItSitsInButNoGoalLiesInOne) {
  EsdfLayer esdf = AnalyticEsdf(SlotWorld(1.0f), kLo, kHi);
  // Unobserved within 0.25 m of the start and of a second point: what a camera does not see.
  const Eigen::Vector3f blind(0.0f, -0.6f, 0.0f);
  const GridGeometry& g = esdf.geometry();
  for (const Eigen::Vector3f& centre : {kStart, blind})
    for (float dz = -0.3f; dz <= 0.3f; dz += kVoxel)
      for (float dy = -0.3f; dy <= 0.3f; dy += kVoxel)
        for (float dx = -0.3f; dx <= 0.3f; dx += kVoxel) {
          const Eigen::Vector3f p = centre + Eigen::Vector3f(dx, dy, dz);
          if ((p - centre).norm() < 0.25f) esdf.FindVoxel(g.VoxelOf(p))->flags = 0;
        }
  PathPlannerOptions options;
  options.robot_radius = 0.3f;
  const PathPlanner planner(esdf, options);
  EXPECT_EQ(planner.Clearance(kStart), -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(planner.Plan(kStart, kGoal).found);
  EXPECT_FALSE(planner.Plan(kGoal, blind).found) << "an unobserved goal is not a place to go";
}

TEST(PathPlanner, ARobotFoundNearerAWallThanItsRadiusLeavesWithoutComingNearer) {
  const Sdf world = SlotWorld(1.0f);
  const EsdfLayer esdf = AnalyticEsdf(world, kLo, kHi);
  PathPlannerOptions options;
  options.robot_radius = 0.3f;
  const PathPlanner planner(esdf, options);
  const Eigen::Vector3f close(0.85f, 0.6f, 0.0f);  // 0.15 m from the wall
  const PlannedPath away = planner.Plan(close, kStart);
  ASSERT_TRUE(away.found);
  EXPECT_GE(LeastTrueClearance(away, world), 0.15f - 1e-3f);
  // Past twice its radius from where it sat, the path keeps the full clearance again.
  for (std::size_t i = 1; i < away.points.size(); ++i)
    if ((away.points[i] - close).norm() > 0.6f) EXPECT_GE(world(away.points[i]), 0.3f - 1e-3f);
  EXPECT_FALSE(planner.Plan({1.05f, 0.6f, 0.0f}, kStart).found) << "inside the wall there is no way out";
  // A pocket: clearance 0.32 m at the start, 0.28 m a voxel away on every side (a dip two voxels
  // wide in the field around it), which no path leaves at the full 0.3 m.
  EsdfLayer dip = AnalyticEsdf([](const Eigen::Vector3f&) { return 1.0f; }, kLo, kHi);
  const GridGeometry& g = dip.geometry();
  const Eigen::Vector3f pocket = g.VoxelCenter(g.VoxelOf({0.0f, 0.0f, 0.0f}));
  for (const Eigen::Vector3f& p : {pocket, Eigen::Vector3f(0.5f, 0.0f, 0.0f)}) {
    const GlobalVoxelIndex c = g.VoxelOf(p);
    for (int64_t dz = -2; dz <= 2; ++dz)
      for (int64_t dy = -2; dy <= 2; ++dy)
        for (int64_t dx = -2; dx <= 2; ++dx) dip.FindVoxel({c.x + dx, c.y + dy, c.z + dz})->distance = 0.28f;
    dip.FindVoxel(c)->distance = 0.32f;
  }
  const PathPlanner in_dip(dip, options);
  EXPECT_TRUE(in_dip.Plan(pocket, {1.5f, 0.0f, 0.0f}).found) << "the robot leaves the pocket it sits in";
  EXPECT_FALSE(in_dip.SegmentFree({0.3f, 0.0f, 0.0f}, {0.7f, 0.0f, 0.0f})) << "but nowhere else passes 0.28 m";
}

TEST(PathPlanner, EndsWithoutClearanceAndBadOptionsAreRefused) {
  const EsdfLayer esdf = AnalyticEsdf(SlotWorld(1.0f), kLo, kHi);
  PathPlannerOptions options;
  const PathPlanner planner(esdf, options);
  EXPECT_FALSE(planner.Plan({1.1f, 0.8f, 0.0f}, kGoal).found);  // inside the wall
  EXPECT_FALSE(planner.Plan(kStart, {0.85f, 0.6f, 0.0f}).found);  // 0.15 m from it
  EXPECT_FALSE(planner.SegmentFree({0.0f, 0.6f, 0.0f}, {2.2f, 0.6f, 0.0f}));  // straight through the wall
  options.robot_radius = -1;
  try {
    PathPlanner bad(esdf, options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "planner.path.robot_radius: must be a finite distance of at least 0 m, got -1");
  }
}

}  // namespace
}  // namespace confmap
