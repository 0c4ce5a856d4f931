#include "confmap/tsdf/weighting.h"

#include <gtest/gtest.h>

#include <cmath>

namespace confmap {
namespace {

constexpr float kTau = 0.2f, kEta = 0.05f;

WeightInputs At(float sdf, float depth = 2.0f, float c1 = 0.8f, float c2 = 0.3f) {
  return {sdf, kTau, kEta, depth, c1, c2};
}

TEST(Weighting, ConstantIsOneUpToTheBackOfTheBand) {
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConstant, At(0.1f)), 1.0f);
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConstant, At(-0.15f)), 1.0f);
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConstant, At(-0.21f)), 0.0f);
}

TEST(Weighting, InverseSquareIsVoxbloxQuadraticWithLinearDropOff) {
  const float z = 2.0f;
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kInverseSquare, At(0.1f, z)), 1.0f / (z * z));
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kInverseSquare, At(-0.04f, z)), 1.0f / (z * z));
  // −τ < ρ < −η: (1/z²)(ρ + τ)/(τ − η)
  const float rho = -0.12f;
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kInverseSquare, At(rho, z)), (1.0f / (z * z)) * (rho + kTau) / (kTau - kEta));
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kInverseSquare, At(-0.25f, z)), 0.0f);
}

TEST(Weighting, ConfidenceUsesVoxelPixelInFrontAndSurfacePixelBehind) {
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConfidence, At(0.15f)), 0.8f);   // C₁
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConfidence, At(-0.03f)), 0.8f);  // still in front of −η
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConfidence, At(-0.1f)), 0.3f);   // C₂
  EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConfidence, At(-0.3f)), 0.0f);
}

TEST(Weighting, ConfidenceInverseSquareIsTheProduct) {
  for (float rho : {0.1f, -0.02f, -0.1f, -0.19f}) {
    const WeightInputs in = At(rho, 3.0f);
    EXPECT_FLOAT_EQ(ComputeWeight(Weighting::kConfidenceInverseSquare, in),
                    ComputeWeight(Weighting::kConfidence, in) * ComputeWeight(Weighting::kInverseSquare, in));
  }
}

TEST(WeightUpdate, AverageRuleTracksTheRecentWeight) {
  // Ω₁ = ω₁, Ωₖ₊₁ = (Ωₖ + ωₖ₊₁)/2: a constant ω keeps Ω = ω however often the voxel is seen.
  TsdfVoxel voxel;
  const float w = 0.8f;
  for (int k = 1; k <= 8; ++k) {
    FuseVoxel(voxel, WeightUpdate::kAverage, 1e4f, 0.05f, w, w, 0);
    EXPECT_FLOAT_EQ(voxel.weight, w) << "after " << k;
    EXPECT_FLOAT_EQ(voxel.confidence, voxel.weight);
  }
  // The sequence for changing confidences: 0.8, then (0.8 + 0.2)/2 = 0.5, then (0.5 + 0.6)/2 = 0.55.
  FuseVoxel(voxel, WeightUpdate::kAverage, 1e4f, 0.05f, 0.2f, 0.2f, 0);
  EXPECT_FLOAT_EQ(voxel.weight, 0.5f);
  FuseVoxel(voxel, WeightUpdate::kAverage, 1e4f, 0.05f, 0.6f, 0.6f, 0);
  EXPECT_FLOAT_EQ(voxel.weight, 0.55f);
  // Ω_max caps it.
  FuseVoxel(voxel, WeightUpdate::kAverage, 0.3f, 0.05f, 0.6f, 0.6f, 0);
  EXPECT_FLOAT_EQ(voxel.weight, 0.3f);
}

TEST(WeightUpdate, AccumulateRuleSumsAndClamps) {
  TsdfVoxel voxel;
  for (int k = 1; k <= 5; ++k) {
    FuseVoxel(voxel, WeightUpdate::kAccumulate, 3.0f, 0.0f, 1.0f, 1.0f, 0);
    EXPECT_FLOAT_EQ(voxel.weight, std::min<float>(k, 3.0f));
    EXPECT_FLOAT_EQ(voxel.confidence, voxel.weight);
  }
}

TEST(WeightUpdate, DecoupledAccumulatesWeightButAveragesConfidence) {
  TsdfVoxel voxel;
  const float w[] = {0.5f, 0.25f, 1.0f};
  const float c[] = {0.9f, 0.5f, 0.7f};
  float expected_weight = 0, expected_confidence = 0;
  for (int k = 0; k < 3; ++k) {
    FuseVoxel(voxel, WeightUpdate::kDecoupled, 1e4f, 0.0f, w[k], c[k], 0);
    expected_weight += w[k];
    expected_confidence = k == 0 ? c[0] : 0.5f * (expected_confidence + c[k]);
    EXPECT_FLOAT_EQ(voxel.weight, expected_weight);
    EXPECT_FLOAT_EQ(voxel.confidence, expected_confidence);
  }
}

TEST(WeightUpdate, DistanceIsTheWeightedMean) {
  TsdfVoxel voxel;
  FuseVoxel(voxel, WeightUpdate::kAccumulate, 1e4f, 0.1f, 1.0f, 1.0f, 100);
  FuseVoxel(voxel, WeightUpdate::kAccumulate, 1e4f, -0.2f, 3.0f, 1.0f, 200);
  EXPECT_NEAR(voxel.distance, (1.0f * 0.1f + 3.0f * -0.2f) / 4.0f, 1e-7f);
  EXPECT_EQ(voxel.intensity, 175);
}

}  // namespace
}  // namespace confmap
