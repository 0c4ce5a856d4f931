#include "confmap/mesh/voxel_confidence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "confmap/mesh/marching_cubes.h"
#include "confmap/tsdf/weighting.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

constexpr float kVoxel = 0.05f;

TsdfVoxel Fused(const std::vector<float>& distances, float confidence) {
  TsdfVoxel v;
  for (float d : distances) FuseVoxel(v, WeightUpdate::kDecoupled, 1e9f, d, 1.0f, confidence, 0.0f);
  return v;
}

// The ground plane seen from 1.6 m in twenty frames with N(0, 1 cm) depth noise (draw `seed`),
// fused with confidence weights under the decoupled update. Frames 14, 17 and 19 go 3 cm (3σ)
// deeper where `offset` says so of the pixel's world point.
TsdfLayer FuseNoisyPlane(IntegratorKind kind, int seed, const std::function<bool(const Eigen::Vector3d&)>& offset) {
  const PinholeCamera cam = testing::SmallCamera();
  const DepthFrame exact =
      testing::RenderFrame(testing::GroundPlaneScene(), cam, testing::LookAt({0.2, -0.1, 1.6}, {0, 0, 0}));
  TsdfOptions o = testing::AnalyticTsdfOptions(kVoxel, kind, DistanceModel::kRay);
  o.weighting = Weighting::kConfidence;
  o.weight_update = WeightUpdate::kDecoupled;
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  for (int k = 0; k < 20; ++k) {
    DepthFrame f = exact;
    f.depth = exact.depth.clone();
    cv::Mat noise(f.depth.size(), CV_32F);
    cv::RNG(seed * 100 + k).fill(noise, cv::RNG::NORMAL, 0.0, 0.01);
    f.depth += noise;
    if (k == 14 || k == 17 || k == 19)
      for (int v = 0; v < cam.height; ++v)
        for (int u = 0; u < cam.width; ++u)
          if (offset(exact.T_world_cam * cam.Backproject(u, v, exact.depth.at<float>(v, u)))) f.depth.at<float>(v, u) += 0.03f;
    f.confidence = cv::Mat(f.depth.size(), CV_32F, cv::Scalar(0.9f));
    integrator->Integrate(f, layer);
  }
  return layer;
}

const auto kNowhere = [](const Eigen::Vector3d&) { return false; };

TEST(VoxelConfidence, FallsWithTheSpreadOfTheFramesAndRisesWithTheirNumber) {
  VoxelConfidenceOptions o;  // consistency, s = 0.5, s₀ = 1 voxel
  o.mode = VoxelConfidenceMode::kConsistency;
  o.spread_voxels = 0.5f;
  const std::vector<float> twenty(20, 0.01f);
  std::vector<float> offset = twenty;
  offset[5] = offset[12] = offset[18] = 0.06f;  // three frames a voxel off
  const float once = ReportedConfidence(Fused({0.01f}, 0.8f), o, kVoxel);
  const float many = ReportedConfidence(Fused(twenty, 0.8f), o, kVoxel);
  const float spread = ReportedConfidence(Fused(offset, 0.8f), o, kVoxel);
  // One frame: SE = s₀ = 2s, so 0.8 / (1 + 4); twenty that agree: SE² = s₀²/20, 0.8 / 1.2.
  EXPECT_NEAR(once, 0.8f / 5.0f, 1e-6);
  EXPECT_NEAR(many, 0.8f / 1.2f, 1e-5);
  EXPECT_LT(spread, many);
  EXPECT_GT(spread, once);
  // Control: the paper's pixel mean sees none of it.
  VoxelConfidenceOptions paper;
  paper.mode = VoxelConfidenceMode::kPixelMean;
  for (const std::vector<float>* d : {&twenty, static_cast<const std::vector<float>*>(&offset)}) EXPECT_FLOAT_EQ(ReportedConfidence(Fused(*d, 0.8f), paper, kVoxel), 0.8f);
  // Unknown statistics (a format-1 map) report the pixel mean.
  TsdfVoxel old = Fused(twenty, 0.8f);
  old.distance_variance = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FLOAT_EQ(ReportedConfidence(old, o, kVoxel), 0.8f);
}

// The same through both integrators and the surface voxel cloud: twenty noisy frames of a plane,
// and the same with three 3σ deeper. The offset lowers the reported confidence by more than other
// noise does (control: a second noise draw without the offset). With s₀ = 1 voxel the drop is small
// (the 3σ offset spreads the distance by a quarter voxel), but it is there.
TEST(VoxelConfidence, SurfaceVoxelsOfDisagreeingFramesReportLessInBothIntegrators) {
  auto median_confidence = [&](IntegratorKind kind, bool offset, int seed) {
    const TsdfLayer layer =
        offset ? FuseNoisyPlane(kind, seed, [](const Eigen::Vector3d&) { return true; }) : FuseNoisyPlane(kind, seed, kNowhere);
    MeshOptions mesh;
    mesh.voxel_confidence.mode = VoxelConfidenceMode::kConsistency;  // the frames' spread alone
    std::vector<float> c = ExtractSurfaceVoxels(layer, mesh).properties[0].values;
    EXPECT_GE(c.size(), 200u);
    std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
    return c[c.size() / 2];
  };
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    const float consistent = median_confidence(kind, false, 1), other = median_confidence(kind, false, 2);
    const float offset = median_confidence(kind, true, 1);
    std::printf("%s: median reported confidence %.4f consistent, %.4f other noise, %.4f with three frames offset\n",
                EnumToString(kind).c_str(), consistent, other, offset);
    EXPECT_LT(offset, consistent) << EnumToString(kind);
    EXPECT_GT(consistent - offset, 3 * std::abs(consistent - other)) << EnumToString(kind);
    EXPECT_LE(consistent, 0.9f) << EnumToString(kind);
  }
}

// Twenty noisy frames of a plane, and the same with a 20 cm square of it 3σ deeper in three of them:
// the square's voxels then lie off the surface their neighbours agree on. Against the same frames
// without the offset, the neighbourhood confidence lowers the square (relative to the plane 45 cm
// and more from it) by more than the frames' spread alone does (consistency), and by more than a
// second noise draw moves it (control).
TEST(VoxelConfidence, NeighbourhoodLowersVoxelsOffTheSurfaceTheirNeighboursAgreeOn) {
  auto in_square = [](const Eigen::Vector3d& p, double half) { return std::abs(p.x()) < half && std::abs(p.y()) < half; };
  // Mean confidence of the square's voxels over that of the voxels 45 cm or more from it.
  auto square_over_rest = [&](IntegratorKind kind, VoxelConfidenceMode mode, bool offset, int seed) {
    const TsdfLayer layer = offset ? FuseNoisyPlane(kind, seed, [&](const Eigen::Vector3d& p) { return in_square(p, 0.1); })
                                   : FuseNoisyPlane(kind, seed, kNowhere);
    MeshOptions mesh;
    mesh.voxel_confidence.mode = mode;
    const PointCloud cloud = ExtractSurfaceVoxels(layer, mesh);
    double square = 0, rest = 0;
    int n_square = 0, n_rest = 0;
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      const Eigen::Vector3d p = cloud.points[i].cast<double>();
      const double c = cloud.properties[0].values[i];
      if (in_square(p, 0.08)) square += c, ++n_square;
      else if (!in_square(p, 0.45)) rest += c, ++n_rest;
    }
    EXPECT_GE(n_square, 9);
    EXPECT_GE(n_rest, 40);
    return (square / n_square) / (rest / n_rest);
  };
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    auto drop = [&](VoxelConfidenceMode mode, bool offset, int seed) {
      return square_over_rest(kind, mode, offset, seed) / square_over_rest(kind, mode, false, 1);
    };
    const double neighbourhood = drop(VoxelConfidenceMode::kNeighbourhood, true, 1);
    const double spread_only = drop(VoxelConfidenceMode::kConsistency, true, 1);
    const double other_noise = drop(VoxelConfidenceMode::kNeighbourhood, false, 2);
    std::printf("%s: the square against the plane, offset over not: %.3f neighbourhood, %.3f consistency; "
                "other noise %.3f\n", EnumToString(kind).c_str(), neighbourhood, spread_only, other_noise);
    EXPECT_LT(neighbourhood, 0.95) << EnumToString(kind);
    EXPECT_LT(neighbourhood, spread_only - 0.03) << EnumToString(kind);
    EXPECT_GT(1.0 - neighbourhood, 3 * std::abs(1.0 - other_noise)) << EnumToString(kind);
  }
}

// A plane of voxels one voxel thick at z = 0, all seen by five frames: with too few neighbours a
// voxel reports exactly its consistency; on the plane one voxel a fifth of a voxel off it reports
// less than its neighbours, and the same plane without the offset (control) reports alike; a voxel
// without statistics (a format-1 map) reports its pixel mean.
TEST(VoxelConfidence, NeighbourhoodOnALayerSetByHand) {
  auto layer_of = [](int half, float bump) {
    TsdfLayer layer(GridGeometry(kVoxel, 16));
    for (int z = -1; z <= 1; ++z)
      for (int y = -half; y <= half; ++y)
        for (int x = -half; x <= half; ++x) {
          const GlobalVoxelIndex g{x, y, z};
          TsdfVoxel& v = layer.Allocate(layer.geometry().BlockOf(g)).voxel(layer.geometry().LinearIndex(layer.geometry().LocalOf(g)));
          // The surface at z = 0.2 voxel in the voxels' own frame (centres at (z + ½)·μ).
          v.distance = (z + 0.5f - 0.2f) * kVoxel + (x == 0 && y == 0 && z == 0 ? bump : 0.0f);
          v.weight = 5.0f;
          v.confidence = 0.8f;
          v.distance_variance = 1e-5f;
          v.observations = 5;
        }
    return layer;
  };
  MeshOptions mesh;
  mesh.min_weight = 1.0f;
  VoxelConfidenceOptions alone = mesh.voxel_confidence;
  alone.mode = VoxelConfidenceMode::kConsistency;
  auto at_origin = [&](const TsdfLayer& layer) {
    const PointCloud cloud = ExtractSurfaceVoxels(layer, mesh);
    for (std::size_t i = 0; i < cloud.points.size(); ++i)
      if ((cloud.points[i] - Eigen::Vector3f(0.5f, 0.5f, 0.5f) * kVoxel).norm() < 1e-4f) return cloud.properties[0].values[i];
    ADD_FAILURE() << "no surface voxel at the origin";
    return 0.0f;
  };
  // A plane of one voxel: one surface voxel, no neighbourhood.
  const TsdfLayer lone = layer_of(0, 0.0f);
  const float lone_confidence = at_origin(lone);
  EXPECT_FLOAT_EQ(lone_confidence, ReportedConfidence(*lone.FindVoxel({0, 0, 0}), alone, kVoxel));

  const float flat = at_origin(layer_of(8, 0.0f)), bumped = at_origin(layer_of(8, -0.2f * kVoxel));
  // A corner voxel, 11 voxels from the bump: beyond its neighbourhood, so the bump leaves it alone.
  const float corner_flat = ExtractSurfaceVoxels(layer_of(8, 0.0f), mesh).properties[0].values[0];
  const float corner_bumped = ExtractSurfaceVoxels(layer_of(8, -0.2f * kVoxel), mesh).properties[0].values[0];
  std::printf("flat %.4f, bumped %.4f; a corner %.4f and %.4f; alone %.4f\n", flat, bumped, corner_flat,
              corner_bumped, lone_confidence);
  EXPECT_GT(flat, 2 * lone_confidence);  // the plane vouches for a voxel that agrees with it
  EXPECT_LT(bumped, 0.5f * flat);
  EXPECT_FLOAT_EQ(corner_bumped, corner_flat);

  TsdfLayer old = layer_of(8, 0.0f);
  old.FindVoxel({0, 0, 0})->distance_variance = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FLOAT_EQ(at_origin(old), 0.8f);
}

// A neighbourhood wider than the 16-voxel windows it is gathered in, or not a number, is refused
// by name; 1 and 16 voxels (control) are taken.
TEST(VoxelConfidence, ANeighbourhoodRadiusOutOfRangeIsRefusedByName) {
  const TsdfLayer layer(GridGeometry(kVoxel, 16));
  MeshOptions mesh;
  for (float radius : {0.5f, 17.0f, std::numeric_limits<float>::quiet_NaN()}) {
    mesh.voxel_confidence.neighbourhood_voxels = radius;
    try {
      ExtractSurfaceVoxels(layer, mesh);
      ADD_FAILURE() << radius;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("mesh.voxel_confidence.neighbourhood_voxels: expected a radius of 1 to 16"),
                std::string::npos)
          << e.what();
    }
  }
  for (float radius : {1.0f, 16.0f}) {
    mesh.voxel_confidence.neighbourhood_voxels = radius;
    EXPECT_NO_THROW(ExtractSurfaceVoxels(layer, mesh)) << radius;
  }
}

}  // namespace
}  // namespace confmap
