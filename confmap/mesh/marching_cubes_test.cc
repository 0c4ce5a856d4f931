#include "confmap/mesh/marching_cubes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/error.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

constexpr float kVoxel = 0.05f;

TsdfLayer FuseSphere(const Eigen::Vector3d& center, double radius, int voxels_per_side) {
  TsdfOptions o;
  o.voxel_size = kVoxel;
  o.voxels_per_side = voxels_per_side;
  o.truncation = 4 * kVoxel;
  o.weighting = Weighting::kConstant;
  o.weight_update = WeightUpdate::kAccumulate;
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  std::vector<Transform> poses = testing::OrbitPoses(center, 2.6, 0.8, 8);
  for (const auto& p : testing::OrbitPoses(center, 2.0, -1.6, 4)) poses.push_back(p);
  poses.push_back(testing::LookAt(center + Eigen::Vector3d(0.05, 0.02, 2.8), center));
  poses.push_back(testing::LookAt(center + Eigen::Vector3d(-0.04, 0.03, -2.8), center));
  const sim::Scene scene = testing::SphereScene(center, radius);
  for (const auto& p : poses) integrator->Integrate(testing::RenderFrame(scene, testing::SmallCamera(), p), layer);
  return layer;
}

TEST(MarchingCubes, SphereMeshIsAccurateWatertightAndFacesOutward) {
  const Eigen::Vector3d center(0.13, -0.07, 0.21);  // off the grid, across many block borders
  const double radius = 0.8;
  for (int side : {8, 16}) {
    const TsdfLayer layer = FuseSphere(center, radius, side);
    const Mesh mesh = ExtractMesh(layer, MeshOptions{});
    ASSERT_GT(mesh.triangles.size(), 1000u);
    std::vector<double> errors;
    for (const auto& v : mesh.vertices) errors.push_back(std::abs((v.cast<double>() - center).norm() - radius) / kVoxel);
    std::sort(errors.begin(), errors.end());
    double mean = 0;
    for (double e : errors) mean += e;
    mean /= errors.size();
    // Most vertices sit within a few hundredths of a voxel; the tail comes from grazing views,
    // where the tangent-plane distance misfits the curvature (see the TSDF sphere test).
    EXPECT_LT(mean, 0.1) << side;
    EXPECT_LT(errors[errors.size() / 2], 0.05) << side;
    EXPECT_LT(errors[errors.size() * 9 / 10], 0.2) << side;
    EXPECT_LT(errors.back(), 1.0) << side;

    // Watertight: every edge is shared by exactly two triangles, used once in each direction.
    std::map<std::pair<int, int>, int> directed;
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
    for (const auto& [edge, count] : directed) {
      ASSERT_EQ(count, 1) << "edge used twice in one direction";
      ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "open edge " << edge.first << "-" << edge.second;
    }
    // A closed genus-0 surface: V − E + F = 2.
    const long euler = static_cast<long>(mesh.vertices.size()) - static_cast<long>(directed.size() / 2) +
                       static_cast<long>(mesh.triangles.size());
    EXPECT_EQ(euler, 2) << side;

    double mean_cos = 0;
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const double c = mesh.normals[i].dot((mesh.vertices[i].cast<double>() - center).cast<float>().normalized());
      ASSERT_GT(c, 0.0) << "normal faces inward";
      mean_cos += c;
    }
    EXPECT_GT(mean_cos / mesh.vertices.size(), 0.98);
  }
}

TEST(MarchingCubes, PlaneMeshVerticesWithinFifthOfVoxel) {
  TsdfOptions o;
  o.voxel_size = kVoxel;
  o.voxels_per_side = 8;
  o.truncation = 4 * kVoxel;
  o.weighting = Weighting::kConstant;
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  // A tilted plane through (0, 0, 0.013) with normal (0.2, −0.1, 1).
  sim::Scene scene;
  const Eigen::Vector3d normal = Eigen::Vector3d(0.2, -0.1, 1.0).normalized();
  scene.Add(std::make_shared<sim::Plane>(Eigen::Vector3d(0, 0, 0.013), normal));
  for (const auto& p : testing::OrbitPoses(Eigen::Vector3d::Zero(), 1.2, 1.6, 6))
    integrator->Integrate(testing::RenderFrame(scene, testing::SmallCamera(), p), layer);
  const Mesh mesh = ExtractMesh(layer, MeshOptions{});
  ASSERT_GT(mesh.vertices.size(), 1000u);
  double worst = 0;
  for (const auto& v : mesh.vertices) worst = std::max(worst, std::abs(scene.SignedDistance(v.cast<double>())));
  EXPECT_LT(worst, 0.2 * kVoxel);
  for (const auto& n : mesh.normals) ASSERT_GT(n.cast<double>().dot(normal), 0.9);
}

TEST(MarchingCubes, SurfaceVoxelsLieOnTheSphereAndCarryConfidence) {
  const Eigen::Vector3d center(0.0, 0.0, 0.0);
  const TsdfLayer layer = FuseSphere(center, 0.7, 8);
  MeshOptions options;
  const PointCloud cloud = ExtractSurfaceVoxels(layer, options);
  ASSERT_GT(cloud.points.size(), 1000u);
  ASSERT_EQ(cloud.properties.size(), 5u);
  EXPECT_EQ(cloud.properties[0].name, "confidence");
  EXPECT_EQ(cloud.properties[3].name, "distance_std");
  EXPECT_EQ(cloud.properties[4].name, "observations");
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    // |Φ| < μ/2 and Φ accurate: the centre is within a voxel of the surface.
    EXPECT_LT(std::abs(cloud.points[i].cast<double>().norm() - 0.7), kVoxel);
    EXPECT_GT(cloud.properties[0].values[i], 0.0f);
    EXPECT_GE(cloud.properties[3].values[i], 0.0f);  // never NaN
    EXPECT_LE(cloud.properties[3].values[i], 4 * kVoxel);  // the distances are truncated to ±τ
    EXPECT_GE(cloud.properties[4].values[i], 1.0f);
    EXPECT_LE(cloud.properties[4].values[i], 12.0f);
  }
  // Exact depth: most voxels' views agree on the distance within a fifth of a voxel.
  std::vector<float> spread = cloud.properties[3].values;
  std::nth_element(spread.begin(), spread.begin() + spread.size() / 2, spread.end());
  EXPECT_LT(spread[spread.size() / 2], 0.2f * kVoxel);
}

// NaN passes no comparison, so a NaN threshold would keep every voxel and a NaN colour range would
// index outside the scale: both are refused by name. Control: the same map meshes with the defaults.
TEST(MeshOptions, NonFiniteThresholdsAndRangesAreRefusedByName) {
  const TsdfLayer layer = FuseSphere(Eigen::Vector3d::Zero(), 0.7, 8);
  EXPECT_FALSE(ExtractMesh(layer, MeshOptions()).triangles.empty());
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<std::pair<std::function<void(MeshOptions&)>, std::string>> bad = {
      {[&](MeshOptions& o) { o.min_weight = nan; }, "mesh.min_weight"},
      {[&](MeshOptions& o) { o.min_confidence = nan; }, "mesh.min_confidence"},
      {[&](MeshOptions& o) { o.confidence_min = nan; }, "mesh.confidence_min"},
      {[&](MeshOptions& o) { o.confidence_max = inf; }, "mesh.confidence_max"},
      {[&](MeshOptions& o) { o.confidence_max = -1.0f; }, "mesh.confidence_max"},
      {[&](MeshOptions& o) { o.threads = -1; }, "mesh.threads"}};
  for (const auto& [spoil, field] : bad) {
    MeshOptions o;
    spoil(o);
    for (int call = 0; call < 2; ++call) {
      try {
        if (call == 0) ExtractMesh(layer, o);
        else ExtractSurfaceVoxels(layer, o);
        ADD_FAILURE() << field << " accepted";
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
      }
    }
  }
}

// Control first: the same layer under the default threshold has a surface, so the empty mesh
// above the threshold is the threshold's doing.
TEST(MarchingCubes, VoxelsUnderMinimumWeightMakeNoSurface) {
  const TsdfLayer layer = FuseSphere(Eigen::Vector3d::Zero(), 0.7, 8);
  MeshOptions options;
  EXPECT_GT(ExtractMesh(layer, options).triangles.size(), 1000u);
  options.min_weight = 1e6f;
  EXPECT_TRUE(ExtractMesh(layer, options).triangles.empty());
}

bool SameMesh(const Mesh& a, const Mesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.triangles.size() != b.triangles.size()) return false;
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    if (a.vertices[i] != b.vertices[i] || a.confidence[i] != b.confidence[i] || a.colors[i] != b.colors[i] ||
        !(a.normals[i] == b.normals[i]))
      return false;
  for (std::size_t i = 0; i < a.triangles.size(); ++i)
    if (a.triangles[i] != b.triangles[i]) return false;
  return true;
}

TEST(IncrementalMesher, EveryFrameMatchesAFullRemeshOnNoisyDepthWithCarving) {
  // A ball in a room seen on an orbit, noisy depth with a per-pixel confidence, free space and
  // carving: blocks away from the surface change too, and block borders are crossed everywhere.
  const sim::Scene scene = testing::RoomScene(Eigen::Vector3d(-1.2, -1.2, -0.6), Eigen::Vector3d(1.2, 1.2, 1.2),
                                              Eigen::Vector3d(0.1, -0.05, 0.1), 0.45);
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    TsdfOptions o = testing::AnalyticTsdfOptions(kVoxel, kind, DistanceModel::kRay);
    o.weighting = Weighting::kConfidence;
    o.weight_update = WeightUpdate::kDecoupled;
    o.allocate_free_space = true;
    TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
    const auto integrator = MakeTsdfIntegrator(o);
    MeshOptions mo;
    mo.min_confidence = 0.3f;  // part of what decides a cube, so it must match too
    mo.color = MeshColor::kConfidence;
    IncrementalMesher mesher(mo);
    cv::RNG rng(7);
    std::size_t partial_updates = 0;
    for (const Transform& pose : testing::OrbitPoses(Eigen::Vector3d(0.1, -0.05, 0.1), 1.0, 0.3, 8)) {
      DepthFrame frame = testing::RenderFrame(scene, testing::SmallCamera(), pose);
      cv::Mat noise(frame.depth.size(), CV_32F);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.01);
      frame.depth = frame.depth + noise.mul(frame.depth);
      frame.confidence = cv::Mat(frame.depth.size(), CV_32F);
      rng.fill(frame.confidence, cv::RNG::UNIFORM, 0.0, 1.0);
      integrator->Integrate(frame, layer);
      const IncrementalMesher::UpdateStats stats = mesher.Update(layer);
      partial_updates += stats.blocks_meshed < layer.size();
      const Mesh full = ExtractMesh(layer, mo);
      ASSERT_GT(full.triangles.size(), 100u);
      ASSERT_TRUE(SameMesh(mesher.Assemble(), full)) << EnumToString(kind) << ": incremental mesh differs from a full re-mesh";
    }
    EXPECT_GT(partial_updates, 4u) << EnumToString(kind) << ": later frames re-mesh only part of the map";
    // Control: a frame the mesher has not seen leaves it stale, and the comparison notices.
    integrator->Integrate(testing::RenderFrame(scene, testing::SmallCamera(),
                                               testing::LookAt(Eigen::Vector3d(0.9, 0.9, 0.9), Eigen::Vector3d(0, 0, -0.6))),
                          layer);
    EXPECT_FALSE(SameMesh(mesher.Assemble(), ExtractMesh(layer, mo))) << EnumToString(kind);
    mesher.Update(layer);
    EXPECT_TRUE(SameMesh(mesher.Assemble(), ExtractMesh(layer, mo))) << EnumToString(kind);
  }
}

}  // namespace
}  // namespace confmap
