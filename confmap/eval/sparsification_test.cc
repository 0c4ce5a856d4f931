#include "confmap/eval/sparsification.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

TEST(Sparsification, CurveKeepsMostConfidentFirst) {
  // Four samples, two steps: keep the best 2, then all 4.
  const std::vector<float> error = {1, 0, 1, 0};
  const std::vector<float> confidence = {0.1f, 0.9f, 0.2f, 0.8f};
  const Sparsification s = ComputeSparsification(error, confidence, 2);
  ASSERT_EQ(s.curve.size(), 2u);
  EXPECT_DOUBLE_EQ(s.curve[0], 0.0);
  EXPECT_DOUBLE_EQ(s.curve[1], 0.5);
  EXPECT_DOUBLE_EQ(s.auc, 0.25);
  EXPECT_DOUBLE_EQ(s.auc_optimal, 0.25);
  EXPECT_DOUBLE_EQ(s.auc_random, 0.5);
}

TEST(Sparsification, TiesAreBrokenAsTheirAverage) {
  // All confidences equal: every prefix takes the mean error, whatever the input order.
  const std::vector<float> error = {1, 1, 0, 0};
  const std::vector<float> tied = {0.5f, 0.5f, 0.5f, 0.5f};
  for (double v : SparsificationCurve(error, tied, 4)) EXPECT_DOUBLE_EQ(v, 0.5);
  // A tie group cut in the middle: the first 2 of {0.9 → err 0} ∪ {0.5, 0.5 → err 1, 0} hold
  // 0 + 0.5 of error.
  const std::vector<float> e2 = {0, 1, 0, 1};
  const std::vector<float> c2 = {0.9f, 0.5f, 0.5f, 0.1f};
  const std::vector<double> curve = SparsificationCurve(e2, c2, 4);
  EXPECT_DOUBLE_EQ(curve[0], 0.0);
  EXPECT_DOUBLE_EQ(curve[1], 0.25);
  EXPECT_DOUBLE_EQ(curve[2], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(curve[3], 0.5);
}

TEST(Sparsification, TwentyStepsAndNaNConfidenceRanksLast) {
  std::vector<float> error(100, 0.0f), confidence(100);
  for (int i = 0; i < 100; ++i) confidence[i] = static_cast<float>(i);
  error[0] = 1;  // the least confident sample is the only wrong one
  confidence[0] = std::nanf("");
  const Sparsification s = ComputeSparsification(error, confidence);
  ASSERT_EQ(s.curve.size(), 20u);
  EXPECT_DOUBLE_EQ(s.curve[19], 0.01);
  EXPECT_DOUBLE_EQ(s.auc, 0.01 / 20);
  EXPECT_DOUBLE_EQ(s.auc, s.auc_optimal);
}

TEST(Sparsification, TrapezoidAreaStartsAtTheFirstDensity) {
  // The curve p at p = 0.05 … 1: ∫ p dp from 0.05 to 1 = (1 − 0.05²) / 2, exact for a line.
  std::vector<double> line(20);
  for (int k = 1; k <= 20; ++k) line[k - 1] = k / 20.0;
  EXPECT_NEAR(TrapezoidArea(line), (1 - 0.05 * 0.05) / 2, 1e-12);
  EXPECT_NEAR(TrapezoidArea(std::vector<double>(20, 0.3)), 0.95 * 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(TrapezoidArea({0.7}), 0.0);
  EXPECT_THROW(TrapezoidArea({}), Error);
}

TEST(Sparsification, OptimalBinaryAreaIsTheClosedForm) {
  EXPECT_NEAR(OptimalBinaryArea(0.2), 0.2 + 0.8 * std::log(0.8), 1e-15);
  EXPECT_NEAR(OptimalBinaryArea(0.2), 0.021485, 1e-6);
  EXPECT_DOUBLE_EQ(OptimalBinaryArea(0.0), 0.0);
  EXPECT_DOUBLE_EQ(OptimalBinaryArea(1.0), 1.0);
}

TEST(Sparsification, RejectsBadInput) {
  EXPECT_THROW(SparsificationCurve({}, {}, 20), Error);
  EXPECT_THROW(SparsificationCurve({1, 2}, {1}, 20), Error);
  EXPECT_THROW(SparsificationCurve({1}, {1}, 0), Error);
}

}  // namespace
}  // namespace confmap
