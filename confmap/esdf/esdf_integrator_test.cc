#include "confmap/esdf/esdf_integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "confmap/core/error.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

using testing::LookAt;
using testing::OrbitPoses;
using testing::RenderFrame;
using testing::SmallCamera;

constexpr float kVoxel = 0.05f;
constexpr float kMaxDistance = 1.0f;

TsdfOptions TsdfForEsdf() {
  TsdfOptions o = testing::AnalyticTsdfOptions(kVoxel, IntegratorKind::kProjective, DistanceModel::kPlane);
  o.allocate_free_space = true;
  return o;
}

EsdfOptions Esdf(EsdfVariant variant) {
  EsdfOptions o;
  o.variant = variant;
  o.max_distance = kMaxDistance;
  return o;
}

sim::Scene Room() {
  return testing::RoomScene(Eigen::Vector3d(-1.5, -1.5, 0), Eigen::Vector3d(1.5, 1.5, 1.6), Eigen::Vector3d(0.7, -0.5, 0.7), 0.3);
}

std::vector<Transform> RoomPoses() {
  std::vector<Transform> poses;
  const Eigen::Vector3d c(0, 0, 0.8);
  for (const auto& p : OrbitPoses(c, 0.3, 0.1, 8)) {
    // Face outward from the orbit: the camera looks at the walls, floor and ceiling around it.
    const Eigen::Vector3d eye = p.translation();
    const Eigen::Vector3d out = eye - c;
    for (double tilt : {-0.9, 0.0, 0.9}) poses.push_back(LookAt(eye, eye + Eigen::Vector3d(out.x(), out.y(), 0).normalized() + Eigen::Vector3d(0, 0, tilt)));
  }
  poses.push_back(LookAt(c, c + Eigen::Vector3d(0.01, 0.02, -1)));
  poses.push_back(LookAt(Eigen::Vector3d(-0.3, 0.3, 1.5), Eigen::Vector3d(-0.29, 0.32, 0)));
  poses.push_back(LookAt(c, c + Eigen::Vector3d(-0.01, 0.02, 1)));
  // Around the ball, so its far side is seen too.
  for (double height : {0.5, -0.3})
    for (const auto& p : OrbitPoses(Eigen::Vector3d(0.7, -0.5, 0.7), 0.9, height, 6)) poses.push_back(p);
  return poses;
}

std::vector<Transform> SpherePoses() {
  std::vector<Transform> poses = OrbitPoses(Eigen::Vector3d::Zero(), 2.2, 0.8, 8);
  for (const auto& p : OrbitPoses(Eigen::Vector3d::Zero(), 1.8, -1.4, 4)) poses.push_back(p);
  poses.push_back(LookAt(Eigen::Vector3d(0.05, 0.02, 2.4), Eigen::Vector3d::Zero()));
  poses.push_back(LookAt(Eigen::Vector3d(-0.04, 0.03, -2.4), Eigen::Vector3d::Zero()));
  return poses;
}

TsdfLayer Fuse(const sim::Scene& scene, const std::vector<Transform>& poses, const TsdfOptions& o = TsdfForEsdf()) {
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  for (const auto& pose : poses) integrator->Integrate(RenderFrame(scene, SmallCamera(), pose), layer);
  return layer;
}

struct ErrorStats {
  std::size_t count = 0;
  double max = 0, sum = 0, max_over = 0;  // voxels; max_over: largest (esdf − truth)
  double max_relative_over = 0;          // largest (esdf − truth) / truth beyond one voxel from the surface
  double mean() const { return count ? sum / count : 0; }
};

// Compares every observed ESDF voxel with the analytic distance (clamped to max_distance).
ErrorStats CompareWithTruth(const EsdfLayer& esdf, const sim::Scene& scene, float max_distance) {
  const GridGeometry& g = esdf.geometry();
  ErrorStats s;
  for (const BlockIndex& b : esdf.SortedIndices()) {
    const auto& block = *esdf.Find(b);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const EsdfVoxel& v = block.voxel(i);
      if (!v.observed()) continue;
      const Eigen::Vector3f c = g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i)));
      const double truth = scene.SignedDistance(c.cast<double>());
      const double clamped = std::clamp(truth, -static_cast<double>(max_distance), static_cast<double>(max_distance));
      const double error = (v.distance - clamped) / g.voxel_size();
      s.max = std::max(s.max, std::abs(error));
      s.sum += std::abs(error);
      s.max_over = std::max(s.max_over, error * (truth < 0 ? -1 : 1));
      if (std::abs(truth) > g.voxel_size() && std::abs(truth) < max_distance)
        s.max_relative_over = std::max(s.max_relative_over, (std::abs(v.distance) - std::abs(truth)) / std::abs(truth));
      ++s.count;
    }
  }
  return s;
}

void Print(const char* what, const ErrorStats& s) {
  std::printf("%s: %zu observed voxels, |error| max %.3f mean %.3f voxels, worst relative overestimate %.3f\n", what,
              s.count, s.max, s.mean(), s.max_relative_over);
}

TEST(EsdfIntegrator, SiteVariantWithinOneVoxelOfTheAnalyticDistance) {
  const sim::Scene sphere = testing::SphereScene(Eigen::Vector3d::Zero(), 0.7);
  const sim::Scene room = Room();
  for (const auto& [name, scene, poses] :
       {std::tuple{"sphere", &sphere, SpherePoses()}, std::tuple{"room", &room, RoomPoses()}}) {
    const TsdfLayer tsdf = Fuse(*scene, poses);
    EsdfLayer esdf(tsdf.geometry());
    EsdfIntegrator(Esdf(EsdfVariant::kSite)).UpdateAll(tsdf, esdf);
    const ErrorStats s = CompareWithTruth(esdf, *scene, kMaxDistance);
    Print(name, s);
    EXPECT_GT(s.count, 50000u) << name;
    // Measured max 0.62 (sphere) and 1.00 (room: a voxel at the image's edge, which takes the
    // border pixel's depth), mean 0.09 and 0.03 voxels.
    EXPECT_LE(s.max, 1.05) << name;
    EXPECT_LT(s.mean(), 0.15) << name;
  }
}

TEST(EsdfIntegrator, QuasiEuclideanWithinTheChamferBound) {
  // 26-neighbour paths overestimate a straight line by at most √(4 − 2√2) − 1 = 8.3 %; on top of
  // that the band's own error (under a voxel, as the site variant shows).
  const sim::Scene room = Room();
  const TsdfLayer tsdf = Fuse(room, RoomPoses());
  EsdfLayer esdf(tsdf.geometry());
  EsdfIntegrator(Esdf(EsdfVariant::kQuasiEuclidean)).UpdateAll(tsdf, esdf);
  const ErrorStats s = CompareWithTruth(esdf, room, kMaxDistance);
  Print("room, quasi-Euclidean", s);
  const double bound = (std::sqrt(4 - 2 * std::sqrt(2.0)) - 1) * kMaxDistance / kVoxel + 1.0;
  EXPECT_LT(s.max, bound);
  EXPECT_GT(s.max, 0.5);  // it is not exact: the chamfer error shows up
}

void ExpectSameField(const EsdfLayer& a, const EsdfLayer& b, double max_voxels, double mean_voxels, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  const GridGeometry& g = a.geometry();
  std::size_t count = 0, observed_mismatch = 0;
  double worst = 0, sum = 0;
  for (const BlockIndex& index : a.SortedIndices()) {
    const auto* other = b.Find(index);
    ASSERT_NE(other, nullptr) << what;
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const EsdfVoxel& x = a.Find(index)->voxel(i);
      const EsdfVoxel& y = other->voxel(i);
      if (x.observed() != y.observed() || x.inside() != y.inside() || x.surface() != y.surface()) ++observed_mismatch;
      if (!x.observed() || !y.observed()) continue;
      const double d = std::abs(x.distance - y.distance) / g.voxel_size();
      worst = std::max(worst, d);
      sum += d;
      ++count;
    }
  }
  std::printf("%s: %zu voxels, difference max %.4f mean %.6f voxels\n", what, count, worst, sum / std::max<std::size_t>(1, count));
  EXPECT_EQ(observed_mismatch, 0u) << what;
  EXPECT_LE(worst, max_voxels) << what;
  EXPECT_LE(sum / count, mean_voxels) << what;
}

TEST(EsdfIntegrator, IncrementalUpdatesEqualOneBatchUpdate) {
  const sim::Scene room = Room();
  const std::vector<Transform> poses = RoomPoses();
  for (EsdfVariant variant : {EsdfVariant::kSite, EsdfVariant::kQuasiEuclidean}) {
    EsdfOptions eo = Esdf(variant);
    eo.min_change = 0.0f;  // every change of a surface voxel starts its waves, as a batch sees it
    const EsdfIntegrator esdf_integrator(eo);
    const TsdfOptions to = TsdfForEsdf();
    TsdfLayer tsdf(GridGeometry(to.voxel_size, to.voxels_per_side));
    EsdfLayer incremental(tsdf.geometry());
    auto integrator = MakeTsdfIntegrator(to);
    for (const auto& pose : poses) {
      integrator->Integrate(RenderFrame(room, SmallCamera(), pose), tsdf);
      esdf_integrator.Update(tsdf, incremental);
    }
    // The ESDF took its own change bits and left the mesher's.
    std::size_t mesh_pending = 0;
    for (const BlockIndex& b : tsdf.SortedIndices()) {
      EXPECT_FALSE(tsdf.Find(b)->ChangedFor(ChangeConsumer::kEsdf));
      mesh_pending += tsdf.Find(b)->ChangedFor(ChangeConsumer::kMesh);
    }
    EXPECT_GT(mesh_pending, 0u);
    EsdfLayer batch(tsdf.geometry());
    esdf_integrator.UpdateAll(tsdf, batch);
    // Quasi-Euclidean path lengths have one fixed point; the site variant may settle a voxel on a
    // different one of two nearly equidistant sites, which moves it by a small fraction of a voxel.
    if (variant == EsdfVariant::kQuasiEuclidean) {
      ExpectSameField(incremental, batch, 1e-3, 1e-4, "quasi_euclidean incremental vs batch");
    } else {
      ExpectSameField(incremental, batch, 0.2, 1e-3, "site incremental vs batch");
    }
  }
}

TEST(EsdfIntegrator, ResultsDoNotDependOnThreadCount) {
  const sim::Scene sphere = testing::SphereScene(Eigen::Vector3d(0.1, 0, 0), 0.5);
  const TsdfLayer tsdf = Fuse(sphere, SpherePoses());
  EsdfOptions o = Esdf(EsdfVariant::kSite);
  o.threads = 1;
  EsdfLayer one(tsdf.geometry()), many(tsdf.geometry());
  EsdfIntegrator(o).UpdateAll(tsdf, one);
  o.threads = 3;
  EsdfIntegrator(o).UpdateAll(tsdf, many);
  ExpectSameField(one, many, 0.0, 0.0, "1 vs 3 threads");
}

TEST(EsdfIntegrator, RemovingAnObjectRaisesTheDistancesWhereItWas) {
  sim::Scene with_ball = testing::GroundPlaneScene();
  with_ball.Add(std::make_shared<sim::Sphere>(Eigen::Vector3d(0, 0, 0.5), 0.3));
  const sim::Scene without_ball = testing::GroundPlaneScene();
  std::vector<Transform> poses = OrbitPoses(Eigen::Vector3d(0, 0, 0.4), 1.3, 1.0, 6);
  poses.push_back(LookAt(Eigen::Vector3d(0.1, 0.1, 1.9), Eigen::Vector3d(0, 0, 0)));
  for (EsdfVariant variant : {EsdfVariant::kSite, EsdfVariant::kQuasiEuclidean}) {
    const TsdfOptions to = TsdfForEsdf();
    TsdfLayer tsdf(GridGeometry(to.voxel_size, to.voxels_per_side));
    EsdfLayer esdf(tsdf.geometry());
    const EsdfIntegrator esdf_integrator(Esdf(variant));
    auto integrator = MakeTsdfIntegrator(to);
    for (const auto& p : poses) integrator->Integrate(RenderFrame(with_ball, SmallCamera(), p), tsdf);
    esdf_integrator.Update(tsdf, esdf);
    const Eigen::Vector3f above_ball(0.02f, 0.02f, 0.92f);  // 0.12 m above the ball, 0.92 m above the floor
    const EsdfVoxel* before = esdf.FindVoxel(esdf.geometry().VoxelOf(above_ball));
    ASSERT_NE(before, nullptr);
    ASSERT_TRUE(before->observed());
    EXPECT_NEAR(before->distance, 0.12f, kVoxel) << EnumToString(variant);
    for (int repeat = 0; repeat < 3; ++repeat)
      for (const auto& p : poses) {
        integrator->Integrate(RenderFrame(without_ball, SmallCamera(), p), tsdf);
        esdf_integrator.Update(tsdf, esdf);
      }
    const EsdfVoxel* after = esdf.FindVoxel(esdf.geometry().VoxelOf(above_ball));
    EXPECT_GT(after->distance, 0.8f) << EnumToString(variant);
    // The whole region the ball occupied now lies at least 0.3 m from any surface but the floor.
    const GridGeometry& g = esdf.geometry();
    int checked = 0, wrong = 0;
    for (float z = 0.3f; z < 0.8f; z += kVoxel)
      for (float x = -0.2f; x < 0.2f; x += kVoxel) {
        const GlobalVoxelIndex v = g.VoxelOf(Eigen::Vector3f(x, 0.01f, z));
        const EsdfVoxel* e = esdf.FindVoxel(v);
        if (!e || !e->observed()) continue;
        ++checked;
        const float truth = std::min(g.VoxelCenter(v).z(), kMaxDistance);
        if (std::abs(e->distance - truth) > kVoxel) ++wrong;
      }
    EXPECT_GT(checked, 50) << EnumToString(variant);
    EXPECT_EQ(wrong, 0) << EnumToString(variant);
  }
}

TEST(EsdfIntegrator, InsideIsNegativeAndUnknownStaysUnknown) {
  const sim::Scene sphere = testing::SphereScene(Eigen::Vector3d::Zero(), 0.7);
  // One view only: the far side and the space behind the sphere are never seen.
  const TsdfLayer tsdf = Fuse(sphere, {LookAt(Eigen::Vector3d(0, -2.2, 0.1), Eigen::Vector3d::Zero())});
  EsdfLayer esdf(tsdf.geometry());
  EsdfIntegrator(Esdf(EsdfVariant::kSite)).UpdateAll(tsdf, esdf);
  const GridGeometry& g = esdf.geometry();
  const EsdfVoxel* just_inside = esdf.FindVoxel(g.VoxelOf(Eigen::Vector3f(0.01f, -0.58f, 0.01f)));
  ASSERT_NE(just_inside, nullptr);
  EXPECT_TRUE(just_inside->observed());
  EXPECT_LT(just_inside->distance, 0.0f);
  EXPECT_NEAR(just_inside->distance, -0.12f, kVoxel);
  const EsdfVoxel* behind = esdf.FindVoxel(g.VoxelOf(Eigen::Vector3f(0.01f, 0.9f, 0.01f)));
  EXPECT_TRUE(behind == nullptr || !behind->observed());
  const EsdfVoxel* centre = esdf.FindVoxel(g.VoxelOf(Eigen::Vector3f(0.01f, 0.01f, 0.01f)));
  EXPECT_TRUE(centre == nullptr || !centre->observed());
}

TEST(EsdfIntegrator, RejectsBadOptionsNamingThem) {
  EsdfOptions o;
  o.max_distance = -1;
  try {
    EsdfIntegrator{o};
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("esdf.max_distance"), std::string::npos) << e.what();
  }
  o.max_distance = 10.0f;  // 200 voxels: the site offsets hold 127
  TsdfLayer tsdf(GridGeometry(kVoxel, 8));
  EsdfLayer esdf(tsdf.geometry());
  EXPECT_THROW(EsdfIntegrator(o).UpdateAll(tsdf, esdf), Error);
  EsdfLayer other(GridGeometry(0.1f, 8));
  EXPECT_THROW(EsdfIntegrator(EsdfOptions{}).UpdateAll(tsdf, other), Error);
}

}  // namespace
}  // namespace confmap
