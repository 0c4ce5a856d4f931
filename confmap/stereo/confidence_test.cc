#include "confmap/stereo/confidence.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/stereo/features.h"

namespace confmap {
namespace {

// A one-row feature map of `width` pixels with 2 channels, values given pixel by pixel.
FeatureMap Row(std::initializer_list<float> values, int stride = 1) {
  FeatureMap map;
  map.channels = 2;
  map.stride = stride;
  map.data = cv::Mat(1, static_cast<int>(values.size()), CV_32F);
  int i = 0;
  for (float v : values) map.data.at<float>(0, i++) = v;
  return map;
}

double Cos(double ax, double ay, double bx, double by) {
  return (ax * bx + ay * by) / (std::hypot(ax, ay) * std::hypot(bx, by));
}

TEST(CosineConfidence, MatchesHandComputedCosinesWithBilinearSampling) {
  // Left pixels (1,0) (1,1) (0,1); right pixels (1,0) (0,1) (1,1).
  const FeatureMap left = Row({1, 0, 1, 1, 0, 1});
  const FeatureMap right = Row({1, 0, 0, 1, 1, 1});
  cv::Mat d = (cv::Mat_<float>(1, 3) << 0.0f, 0.5f, 1.25f);
  const cv::Mat c = CosineConfidence(d, left, right, 1);
  EXPECT_NEAR(c.at<float>(0, 0), 1.0, 1e-6);  // (1,0)·(1,0)
  // x = 1, d = 0.5: right sampled at 0.5 = 0.5·(1,0) + 0.5·(0,1) = (0.5, 0.5); left (1,1).
  EXPECT_NEAR(c.at<float>(0, 1), Cos(1, 1, 0.5, 0.5), 1e-6);
  // x = 2, d = 1.25: right at 0.75 = 0.25·(1,0) + 0.75·(0,1); left (0,1).
  EXPECT_NEAR(c.at<float>(0, 2), Cos(0, 1, 0.25, 0.75), 1e-6);
}

TEST(CosineConfidence, NegativeCosineClampsToZeroAndFlatFeatureGivesZero) {
  const FeatureMap left = Row({1, 0, 0, 0});
  const FeatureMap right = Row({-1, 0.5f, 1, 1});
  cv::Mat d = (cv::Mat_<float>(1, 2) << 0.0f, 0.0f);
  const cv::Mat c = CosineConfidence(d, left, right, 1);
  EXPECT_EQ(c.at<float>(0, 0), 0.0f);  // cos < 0
  EXPECT_EQ(c.at<float>(0, 1), 0.0f);  // zero left vector
}

TEST(CosineConfidence, NoConfidenceWhereMatchLeavesRightImageOrDisparityInvalid) {
  const FeatureMap left = Row({1, 0, 1, 0, 1, 0});
  const FeatureMap right = Row({1, 0, 1, 0, 1, 0});
  const float nan = std::nanf("");
  cv::Mat d = (cv::Mat_<float>(1, 3) << 0.5f, nan, -1.0f);  // x − d = −0.5, —, 3 (> W − 1)
  const cv::Mat c = CosineConfidence(d, left, right, 1);
  for (int x = 0; x < 3; ++x) EXPECT_TRUE(std::isnan(c.at<float>(0, x))) << x;
}

TEST(CosineConfidence, StrideTwoSamplesAtScaledPosition) {
  // Feature pixels describe image pixels 0, 2, 4. Image pixel x = 3 with d = 1 samples the left
  // map at 1.5 and the right map at 1.0.
  const FeatureMap left = Row({1, 0, 0, 1, 1, 1}, 2);
  const FeatureMap right = Row({1, 0, 1, 2, 0, 1}, 2);
  cv::Mat d(1, 5, CV_32F, cv::Scalar(1.0f));
  const cv::Mat c = CosineConfidence(d, left, right, 1);
  EXPECT_NEAR(c.at<float>(0, 3), Cos(0.5, 1, 1, 2), 1e-6);
  EXPECT_TRUE(std::isnan(c.at<float>(0, 0)));
  // x = 4, d = 1: left at 2 → (1,1); right at 1.5 → (0.5, 1.5).
  EXPECT_NEAR(c.at<float>(0, 4), Cos(1, 1, 0.5, 1.5), 1e-6);
}

TEST(CosineConfidence, ZeroMeanPatchesGiveTheZncc) {
  cv::Mat left(24, 32, CV_8U), right(24, 32, CV_8U);
  cv::RNG rng(7);
  rng.fill(left, cv::RNG::UNIFORM, 0, 256);
  rng.fill(right, cv::RNG::UNIFORM, 0, 256);
  FeatureOptions options;
  options.kind = FeatureKind::kZeroMeanPatch;
  options.window = 5;
  options.dilation = 1;
  const FeatureMap fl = ComputeFeatures(left, options, 1), fr = ComputeFeatures(right, options, 1);
  const int x = 12, y = 10, disparity = 3;
  cv::Mat d(left.size(), CV_32F, cv::Scalar(static_cast<float>(disparity)));
  const float c = CosineConfidence(d, fl, fr, 2).at<float>(y, x);
  // ZNCC of the 5×5 windows, written out.
  double ml = 0, mr = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      ml += left.at<uint8_t>(y + dy, x + dx) / 25.0;
      mr += right.at<uint8_t>(y + dy, x - disparity + dx) / 25.0;
    }
  double num = 0, vl = 0, vr = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      const double a = left.at<uint8_t>(y + dy, x + dx) - ml, b = right.at<uint8_t>(y + dy, x - disparity + dx) - mr;
      num += a * b;
      vl += a * a;
      vr += b * b;
    }
  EXPECT_NEAR(c, std::max(0.0, num / std::sqrt(vl * vr)), 1e-5);
}

TEST(CosineConfidence, RejectsFeatureMapsThatDisagree) {
  const FeatureMap left = Row({1, 0, 1, 0});
  FeatureMap right = Row({1, 0, 1, 0});
  right.stride = 2;
  cv::Mat d(1, 2, CV_32F, cv::Scalar(0.0f));
  EXPECT_THROW(CosineConfidence(d, left, right, 1), Error);
  EXPECT_THROW(CosineConfidence(d, left, FeatureMap(), 1), Error);
}

TEST(LeftRightConsistency, IsExpOfDisparityDisagreementAtTheRoundedMatch) {
  const float nan = std::nanf("");
  cv::Mat dl = (cv::Mat_<float>(1, 4) << 0.0f, 0.0f, 1.6f, 5.0f);
  cv::Mat dr = (cv::Mat_<float>(1, 4) << 1.5f, nan, 0.5f, 0.0f);
  const cv::Mat c = LeftRightConsistency(dl, dr, 2.0f);
  EXPECT_NEAR(c.at<float>(0, 0), std::exp(-1.5 / 2.0), 1e-6);        // right x = 0
  EXPECT_EQ(c.at<float>(0, 1), 0.0f);                                // right x = 1 has no disparity
  EXPECT_NEAR(c.at<float>(0, 2), std::exp(-(1.6 - 1.5) / 2.0), 1e-6);  // right x = 0.4 → 0
  EXPECT_TRUE(std::isnan(c.at<float>(0, 3)));                        // x − d = −2
}

TEST(ComputeConfidence, CombinedModeIsTheProductAndNeedsRightDisparity) {
  StereoMatch match;
  match.left_features = Row({1, 0, 1, 1});
  match.right_features = Row({1, 1, 1, 0});
  match.disparity = (cv::Mat_<float>(1, 2) << 0.0f, 0.0f);
  ConfidenceOptions options;
  options.mode = ConfidenceMode::kCosineTimesLr;
  EXPECT_THROW(ComputeConfidence(match, options, 1), Error);
  match.disparity_right = (cv::Mat_<float>(1, 2) << 1.0f, 0.0f);
  const cv::Mat c = ComputeConfidence(match, options, 1);
  EXPECT_NEAR(c.at<float>(0, 0), Cos(1, 0, 1, 1) * std::exp(-1.0), 1e-6);
  EXPECT_NEAR(c.at<float>(0, 1), Cos(1, 1, 1, 0), 1e-6);
  options.mode = ConfidenceMode::kCosine;
  EXPECT_NEAR(ComputeConfidence(match, options, 1).at<float>(0, 0), Cos(1, 0, 1, 1), 1e-6);
  EXPECT_EQ(EnumFromString<ConfidenceMode>("cosine", "test"), ConfidenceMode::kCosine);
}

}  // namespace
}  // namespace confmap
