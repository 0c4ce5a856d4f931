#include "confmap/tsdf/weighting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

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

TEST(DistanceStatistics, AConsistentVoxelHasNoSpreadAndAnOffsetOneDoes) {
  // Twenty frames at one distance: no spread. The same with three of them 3 cm off: the weighted
  // variance of the twenty, p·(1 − p)·(3 cm)² with p = 3/20 under equal weights.
  TsdfVoxel same, offset;
  for (int k = 0; k < 20; ++k) {
    FuseVoxel(same, WeightUpdate::kAccumulate, 1e9f, 0.05f, 1.0f, 1.0f, 0.0f);
    const bool off = k == 5 || k == 12 || k == 18;
    FuseVoxel(offset, WeightUpdate::kAccumulate, 1e9f, off ? 0.08f : 0.05f, 1.0f, 1.0f, 0.0f);
  }
  EXPECT_EQ(same.observations, 20);
  EXPECT_EQ(offset.observations, 20);
  EXPECT_NEAR(same.distance_variance, 0.0f, 1e-12f);  // δ is a rounding error
  EXPECT_NEAR(offset.distance_variance, 0.15 * 0.85 * 0.03 * 0.03, 1e-8);
  // Seen once: one observation, no spread.
  TsdfVoxel once;
  FuseVoxel(once, WeightUpdate::kDecoupled, 1e9f, 0.02f, 0.5f, 0.9f, 0.0f);
  EXPECT_EQ(once.observations, 1);
  EXPECT_EQ(once.distance_variance, 0.0f);
}

TEST(DistanceStatistics, TheVarianceInFloatStaysNearADoubleReferenceOver10000Observations) {
  // Distances near the band's far end (0.15 m) with a 2 mm spread, weights from 0.2 to 2: the
  // textbook one-pass form E[ρ²] − E[ρ]² would lose four of float's seven digits to cancellation.
  std::mt19937 rng(11);
  std::normal_distribution<double> distance(0.15, 0.002);
  std::uniform_real_distribution<double> weight(0.2, 2.0);
  std::vector<double> x, w;
  TsdfVoxel v;
  float sum_w = 0, sum_wx = 0, sum_wxx = 0;
  for (int k = 0; k < 10000; ++k) {
    x.push_back(static_cast<float>(distance(rng)));
    w.push_back(static_cast<float>(weight(rng)));
    FuseVoxel(v, WeightUpdate::kAccumulate, 1e9f, static_cast<float>(x.back()), static_cast<float>(w.back()), 1.0f, 0.0f);
    sum_w += static_cast<float>(w.back());
    sum_wx += static_cast<float>(w.back() * x.back());
    sum_wxx += static_cast<float>(w.back() * x.back() * x.back());
  }
  double W = 0, mean = 0, var = 0;
  for (std::size_t k = 0; k < x.size(); ++k) W += w[k], mean += w[k] * x[k];
  mean /= W;
  for (std::size_t k = 0; k < x.size(); ++k) var += w[k] * (x[k] - mean) * (x[k] - mean);
  var /= W;
  const double error = std::abs(v.distance_variance - var) / var;
  const double naive = std::abs((sum_wxx / sum_w - (sum_wx / sum_w) * (sum_wx / sum_w)) - var) / var;
  std::printf("variance %.4g (double reference %.4g): relative error %.2g; one-pass sums in float %.2g\n",
              v.distance_variance, var, error, naive);
  EXPECT_LT(error, 1e-3);
  EXPECT_NEAR(v.distance, mean, 1e-5);
  EXPECT_EQ(v.observations, 10000);
  EXPECT_GT(naive, 10 * error);  // control: the form it avoids
}

TEST(DistanceStatistics, MergingTwoVoxelsGivesTheVarianceOfAllTheirObservations) {
  // Chan's parallel form: a voxel fused from frames 0–9 merged with one from 10–19 equals the
  // voxel of all twenty.
  TsdfVoxel a, b, all;
  for (int k = 0; k < 20; ++k) {
    const float x = 0.01f * static_cast<float>((k * 7) % 5), weight = 0.5f + 0.1f * static_cast<float>(k % 3);
    FuseVoxel(k < 10 ? a : b, WeightUpdate::kAccumulate, 1e9f, x, weight, 1.0f, 0.0f);
    FuseVoxel(all, WeightUpdate::kAccumulate, 1e9f, x, weight, 1.0f, 0.0f);
  }
  FuseVoxel(a, WeightUpdate::kAccumulate, 1e9f, b.distance, b.weight, b.confidence, 0.0f, b.distance_variance,
            b.observations);
  EXPECT_NEAR(a.distance, all.distance, 1e-6);
  EXPECT_NEAR(a.distance_variance, all.distance_variance, 1e-6 * all.distance_variance + 1e-12);
  EXPECT_EQ(a.observations, 20);
  EXPECT_GT(all.distance_variance, 1e-5);
}

}  // namespace
}  // namespace confmap
