#include "confmap/mesh/voxel_confidence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

TEST(VoxelConfidence, FallsWithTheSpreadOfTheFramesAndRisesWithTheirNumber) {
  const VoxelConfidenceOptions o;  // consistency, s = 0.5, s₀ = 1 voxel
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
  const PinholeCamera cam = testing::SmallCamera();
  const DepthFrame exact =
      testing::RenderFrame(testing::GroundPlaneScene(), cam, testing::LookAt({0.2, -0.1, 1.6}, {0, 0, 0}));
  auto median_confidence = [&](IntegratorKind kind, bool offset, int seed) {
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
      if (offset && (k == 14 || k == 17 || k == 19)) f.depth += 0.03;
      f.confidence = cv::Mat(f.depth.size(), CV_32F, cv::Scalar(0.9f));
      integrator->Integrate(f, layer);
    }
    MeshOptions mesh;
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

}  // namespace
}  // namespace confmap
