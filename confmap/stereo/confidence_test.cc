#include "confmap/stereo/confidence.h"

#include <cmath>
#include <limits>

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

// Features computed on demand give the cosine of the materialised maps: over smooth surfaces
// (neighbouring matches within a few columns, the vector path), across depth edges and outliers
// (the per-pixel path), at the row's last pixels, and where matches are invalid or leave the image.
TEST(CosineConfidence, OnDemandFeaturesGiveTheMaterialisedMapsCosine) {
  cv::Mat left(23, 93, CV_8UC3), right(23, 93, CV_8UC3);
  cv::RNG rng(11);
  rng.fill(left, cv::RNG::UNIFORM, 0, 256);
  rng.fill(right, cv::RNG::UNIFORM, 0, 256);
  cv::Mat d(left.size(), CV_32F);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      float v = 6.3f + 0.07f * x + 0.1f * y;                         // a slanted surface
      if (y % 5 == 1) v = rng.uniform(0.0f, 40.0f);                  // outliers everywhere
      if (y % 7 == 3 && x % 3 == 0) v = std::nanf("");               // holes
      if (y == 9) v = x < 40 ? 2.5f : 30.25f;                        // a depth edge
      if (y == 11) v = -3.0f + 0.01f * x;                            // matches right of the image
      d.at<float>(y, x) = v;
    }
  for (const FeatureKind kind : {FeatureKind::kPatchGradient, FeatureKind::kZeroMeanPatch}) {
    FeatureOptions options;
    options.kind = kind;
    StereoMatch materialised, on_demand;
    ComputeFeatures(left, options, 1, materialised.left_features);
    ComputeFeatures(right, options, 1, materialised.right_features);
    PrepareFeatureRows(left, options, on_demand.left_features);
    PrepareFeatureRows(right, options, on_demand.right_features);
    ASSERT_TRUE(on_demand.left_features.data.empty());
    ASSERT_EQ(on_demand.left_features.Width(), 93);
    const cv::Mat want = CosineConfidence(d, materialised.left_features, materialised.right_features, 1);
    const cv::Mat got = CosineConfidence(d, on_demand.left_features, on_demand.right_features, 2);
    int compared = 0;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        const float a = want.at<float>(y, x), b = got.at<float>(y, x);
        ASSERT_EQ(std::isnan(a), std::isnan(b)) << x << "," << y;
        if (std::isnan(a)) continue;
        ASSERT_NEAR(a, b, 2e-5f) << x << "," << y;
        compared += a > 0.0f;
      }
    EXPECT_GT(compared, 600);  // the comparison is not over zeros
    EXPECT_THROW(CosineConfidence(d, on_demand.left_features, materialised.right_features, 1), Error);
  }
}

TEST(PrepareFeatureRows, ReusesItsRowsUnlessACopySharesThem) {
  cv::Mat a(12, 16, CV_8U, cv::Scalar(0)), b(12, 16, CV_8U);
  cv::randu(b, 0, 256);
  FeatureMap map;
  PrepareFeatureRows(a, FeatureOptions(), map);
  const FeatureRows* first = map.rows.get();
  PrepareFeatureRows(b, FeatureOptions(), map);
  EXPECT_EQ(map.rows.get(), first);
  const FeatureMap kept = map;
  PrepareFeatureRows(a, FeatureOptions(), map);
  EXPECT_NE(map.rows.get(), kept.rows.get());
  // The copy still describes b: its rows are not all zero, while a's flat image gives zeros.
  std::vector<float> row(static_cast<std::size_t>(kept.channels) * 16);
  kept.rows->PlanarRow(6, row.data(), 16);
  EXPECT_GT(cv::norm(cv::Mat(row), cv::NORM_INF), 0.1);
  map.rows->PlanarRow(6, row.data(), 16);
  EXPECT_EQ(cv::norm(cv::Mat(row), cv::NORM_INF), 0.0);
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
  const cv::Mat c = LeftRightConsistency(dl, dr, 2.0f, 1);
  EXPECT_NEAR(c.at<float>(0, 0), std::exp(-1.5 / 2.0), 1e-6);        // right x = 0
  EXPECT_EQ(c.at<float>(0, 1), 0.0f);                                // right x = 1 has no disparity
  EXPECT_NEAR(c.at<float>(0, 2), std::exp(-(1.6 - 1.5) / 2.0), 1e-6);  // right x = 0.4 → 0
  EXPECT_TRUE(std::isnan(c.at<float>(0, 3)));                        // x − d = −2
}

TEST(ComputeConfidence, CosineTimesLrIsTheProductAndNeedsRightDisparity) {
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

// A fronto-parallel surface at 20 px with one wrong pixel (an island of 35 px) in the middle.
cv::Mat PlaneWithIsland(int width, int height) {
  cv::Mat d(height, width, CV_32F, cv::Scalar(20.0f));
  d.at<float>(height / 2, width / 2) = 35.0f;
  return d;
}

TEST(DisparityAgreement, CountsNeighboursWithinToleranceOverTheInImageWindow) {
  cv::Mat d = PlaneWithIsland(41, 31);
  d.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(5, 7) = 20.9f;   // within 1 px: agrees
  d.at<float>(5, 9) = 22.5f;   // not within 1 px of 20 nor of 20.9
  const cv::Mat a = DisparityAgreement(d, 2, 2, 1.0f, 1);
  EXPECT_FLOAT_EQ(a.at<float>(20, 30), 1.0f);               // untouched 5x5 window
  EXPECT_FLOAT_EQ(a.at<float>(15, 20), 1.0f / 25.0f);       // the island agrees only with itself
  EXPECT_FLOAT_EQ(a.at<float>(14, 20), 24.0f / 25.0f);      // a neighbour of it: the island disagrees
  EXPECT_FLOAT_EQ(a.at<float>(0, 0), 1.0f);                 // a corner: 3x3 of 3x3 in the image agree
  EXPECT_TRUE(std::isnan(a.at<float>(5, 5)));               // no disparity, no agreement
  EXPECT_FLOAT_EQ(a.at<float>(5, 7), 23.0f / 25.0f);        // NaN at (5,5) and 22.5 at (5,9) disagree
  // Row and column segments.
  EXPECT_FLOAT_EQ(DisparityAgreement(d, 3, 0, 1.0f, 1).at<float>(15, 19), 6.0f / 7.0f);
  EXPECT_FLOAT_EQ(DisparityAgreement(d, 0, 3, 1.0f, 1).at<float>(14, 20), 6.0f / 7.0f);
  // Threads change nothing.
  EXPECT_EQ(cv::norm(a, DisparityAgreement(d, 2, 2, 1.0f, 3), cv::NORM_INF), 0.0);
}

// A slanted surface (the disparity of a floor grows 0.4 px a row) disagrees with itself over a
// square window but not along a row. AgreementConfidence keeps it confident, and still ranks a
// wrong pixel on it far below; with the segments removed (radius 0) the slant would rank low.
TEST(AgreementConfidence, SlantedSurfacesStayConfidentAndIslandsDoNot) {
  cv::Mat d(61, 81, CV_32F);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) d.at<float>(y, x) = 10.0f + 0.4f * y;
  d.at<float>(30, 60) += 7.0f;
  ConfidenceOptions o;
  const cv::Mat square = DisparityAgreement(d, o.agreement_radius, o.agreement_radius, o.agreement_tolerance, 1);
  EXPECT_LT(square.at<float>(30, 40), 0.5f);
  const cv::Mat c = AgreementConfidence(d, o, 1);
  EXPECT_GT(c.at<float>(30, 40), 0.8f);
  EXPECT_LT(c.at<float>(30, 60), 0.1f);
  EXPECT_NEAR(c.at<float>(30, 40), std::pow(square.at<float>(30, 40), 0.25f), 1e-6);  // the row agrees fully
  // Matches that leave the right image have no confidence.
  EXPECT_TRUE(std::isnan(c.at<float>(30, 5)));   // x − d = 5 − 22 < 0
  EXPECT_FALSE(std::isnan(c.at<float>(30, 30)));
}

TEST(ComputeConfidence, CombinedModeMultipliesCosineLrAndAgreement) {
  StereoMatch match;
  match.disparity = cv::Mat(9, 12, CV_32F, cv::Scalar(1.0f));
  match.disparity_right = match.disparity.clone();
  match.disparity_right.at<float>(4, 5) = 3.0f;  // right view disagrees by 2 px for left (4, 6)
  match.left_features.channels = match.right_features.channels = 2;
  match.left_features.data = cv::Mat(9, 24, CV_32F, cv::Scalar(1.0f));
  match.right_features.data = cv::Mat(9, 24, CV_32F, cv::Scalar(1.0f));
  match.right_features.data.at<float>(4, 2 * 5) = 0.0f;  // right pixel (4, 5): feature (0, 1), cos 1/√2
  ConfidenceOptions o;
  ASSERT_EQ(o.mode, ConfidenceMode::kCombined);
  o.cosine_exponent = 0.1f;  // the quality preset's
  ASSERT_TRUE(NeedsRightDisparity(o.mode));
  const cv::Mat c = ComputeConfidence(match, o, 1);
  const float agreement = AgreementConfidence(match.disparity, o, 1).at<float>(4, 6);
  EXPECT_FLOAT_EQ(agreement, 1.0f);
  EXPECT_NEAR(c.at<float>(4, 6), std::pow(1.0 / std::sqrt(2.0), 0.1) * std::exp(-2.0), 1e-5);
  EXPECT_NEAR(c.at<float>(4, 9), 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(c.at<float>(4, 0)));  // x − d < 0
  o.cosine_exponent = 0;
  EXPECT_NEAR(ComputeConfidence(match, o, 1).at<float>(4, 6), std::exp(-2.0), 1e-6);
  o.agreement_radius = 0;
  EXPECT_THROW(ComputeConfidence(match, o, 1), Error);
}

}  // namespace
}  // namespace confmap
