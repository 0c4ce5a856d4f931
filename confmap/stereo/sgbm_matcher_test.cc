#include "confmap/stereo/sgbm_matcher.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/stereo/stereo.h"

namespace confmap {
namespace {

// A random texture seen by a right camera shifted so every pixel has disparity `d`.
std::pair<cv::Mat, cv::Mat> ShiftedTexture(int d) {
  cv::Mat texture(120, 200 + d, CV_8U);
  cv::RNG rng(3);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.8);
  return {texture(cv::Rect(0, 0, 200, 120)).clone(), texture(cv::Rect(d, 0, 200, 120)).clone()};
}

TEST(SgbmMatcher, RecoversAConstantShiftOnEveryColumnWhenPadded) {
  const auto [left, right] = ShiftedTexture(9);
  StereoOptions options;  // OpenCV's 3-way mode with the cosine, as the quality preset runs it
  options.sgbm.mode = SgbmMode::kThreeWay;
  options.confidence.cosine_exponent = 0.1f;
  options.sgbm.num_disparities = 32;
  const StereoMatch match = MakeStereoMatcher(options)->Match(left, right);
  ASSERT_EQ(match.disparity.size(), left.size());
  ASSERT_FALSE(match.disparity_right.empty());  // the default confidence needs it
  int good = 0, total = 0;
  for (int y = 10; y < 110; ++y)
    for (int x = 10; x < 190; ++x) {  // includes columns x < num_disparities
      ++total;
      good += std::abs(match.disparity.at<float>(y, x) - 9.0f) < 0.5f;
    }
  EXPECT_GT(good, 0.95 * total);
  EXPECT_EQ(match.left_features.channels, 75);
  EXPECT_EQ(match.left_features.Width(), 200);
}

// A textured plane whose disparity grows down the image by `slope` px a row, as a floor's or a
// road's does: the right view samples the left's texture `d(y)` columns further on.
struct SlantedPair {
  cv::Mat left, right;
  float d0, slope;
  float Disparity(int y) const { return d0 + slope * y; }
};
SlantedPair VerticallySlantedTexture(float d0, float slope) {
  const int rows = 240, cols = 320;
  cv::Mat texture(rows, cols + 64, CV_32F);
  cv::RNG rng(11);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.2);
  cv::normalize(texture, texture, 10, 245, cv::NORM_MINMAX);
  cv::Mat map_x(rows, cols, CV_32F), map_y(rows, cols, CV_32F);
  SlantedPair pair{cv::Mat(), cv::Mat(), d0, slope};
  for (int shifted = 0; shifted < 2; ++shifted) {
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) {
        map_x.at<float>(y, x) = x + (shifted ? pair.Disparity(y) : 0.0f);
        map_y.at<float>(y, x) = static_cast<float>(y);
      }
    cv::Mat view;
    cv::remap(texture, view, map_x, map_y, cv::INTER_CUBIC);
    view.convertTo(shifted ? pair.right : pair.left, CV_8U);
  }
  return pair;
}

// Mean signed disparity error over the plane's interior, and the share of pixels matched.
std::pair<double, double> SignedError(const SlantedPair& pair, const SgbmOptions& sgbm) {
  StereoOptions options;
  options.sgbm = sgbm;
  options.sgbm.num_disparities = 32;
  const cv::Mat d = MakeStereoMatcher(options)->Match(pair.left, pair.right).disparity;
  double sum = 0;
  int n = 0, total = 0;
  for (int y = 20; y < d.rows - 20; ++y)
    for (int x = 40; x < d.cols - 10; ++x, ++total) {
      const float v = d.at<float>(y, x);
      if (std::isfinite(v)) sum += v - pair.Disparity(y), ++n;
    }
  return {sum / std::max(n, 1), static_cast<double>(n) / total};
}

// OpenCV's 3-way mode aggregates vertical paths from the rows above only, so down a slanted
// plane each match lags towards the disparities of the rows above it: too small where the
// disparity grows downwards, too large where it shrinks. The lag is half the difference of the two
// signed errors (what is common to both, the resampled right view's own offset, is not the
// matcher's). Run upside down as well, the lags cancel. Control: one direction alone.
TEST(SgbmMatcher, BothScanDirectionsCancelTheLagOnAVerticallySlantedPlane) {
  SgbmOptions both;
  both.mode = SgbmMode::kThreeWay;
  ASSERT_TRUE(both.bidirectional);  // the default
  SgbmOptions one_sided = both;
  one_sided.bidirectional = false;
  const SlantedPair growing = VerticallySlantedTexture(6.0f, 0.05f), shrinking = VerticallySlantedTexture(18.0f, -0.05f);
  auto lag = [&](const SgbmOptions& o, double* density) {
    const auto [bias_growing, density_growing] = SignedError(growing, o);
    const auto [bias_shrinking, density_shrinking] = SignedError(shrinking, o);
    std::printf("bidirectional %d: signed error %+.3f px growing, %+.3f px shrinking\n", o.bidirectional,
                bias_growing, bias_shrinking);
    *density = std::min(density_growing, density_shrinking);
    return 0.5 * (bias_shrinking - bias_growing);
  };
  double density_one = 0, density_both = 0;
  const double lag_one = lag(one_sided, &density_one), lag_both = lag(both, &density_both);
  EXPECT_GT(lag_one, 0.03);  // 0.055 px measured
  EXPECT_LT(std::abs(lag_both), 0.2 * lag_one);
  EXPECT_GT(density_one, 0.95);
  EXPECT_NEAR(density_both, density_one, 1e-9);  // averaging changes values, not coverage
}

// The census mode aggregates eight symmetric paths in one pass, so it has no lag to cancel: the
// signed error is the same where the disparity grows down the image and where it shrinks (the
// control, OpenCV's one-sided 3-way mode, lags by 0.055 px in the test above).
TEST(SgbmMatcher, CensusModeHasNoLagOnAVerticallySlantedPlane) {
  SgbmOptions census;
  census.mode = SgbmMode::kCensus;
  SgbmOptions one_sided;
  one_sided.mode = SgbmMode::kThreeWay;
  one_sided.bidirectional = false;
  const SlantedPair growing = VerticallySlantedTexture(6.0f, 0.05f), shrinking = VerticallySlantedTexture(18.0f, -0.05f);
  auto lag = [&](const SgbmOptions& o) {
    const auto [bias_growing, density_growing] = SignedError(growing, o);
    const auto [bias_shrinking, density_shrinking] = SignedError(shrinking, o);
    std::printf("%s: signed error %+.3f px growing, %+.3f px shrinking, density %.3f / %.3f\n",
                EnumToString(o.mode).c_str(), bias_growing, bias_shrinking, density_growing, density_shrinking);
    EXPECT_GT(std::min(density_growing, density_shrinking), 0.95);
    EXPECT_LT(std::max(std::abs(bias_growing), std::abs(bias_shrinking)), 0.15);  // the plane is found
    return 0.5 * (bias_shrinking - bias_growing);
  };
  const double lag_census = lag(census), lag_one_sided = lag(one_sided);
  EXPECT_GT(lag_one_sided, 0.03);
  EXPECT_LT(std::abs(lag_census), 0.3 * lag_one_sided);
}

// Both views come from one aggregated volume: on a constant shift the right view's disparity is
// the shift wherever its match lies inside the left image, as the left's is.
TEST(SgbmMatcher, CensusModeRecoversAConstantShiftInBothViews) {
  const auto [left, right] = ShiftedTexture(9);
  StereoOptions options;
  options.sgbm.num_disparities = 32;
  options.sgbm.mode = SgbmMode::kCensus;
  options.confidence.mode = ConfidenceMode::kCosineTimesLr;  // needs the right view
  const StereoMatch match = MakeStereoMatcher(options)->Match(left, right);
  ASSERT_EQ(match.disparity_right.size(), left.size());
  int good_left = 0, good_right = 0, total = 0;
  for (int y = 10; y < 110; ++y)
    for (int x = 12; x < 188; ++x) {
      ++total;
      good_left += std::abs(match.disparity.at<float>(y, x) - 9.0f) < 0.25f;
      good_right += std::abs(match.disparity_right.at<float>(y, x) - 9.0f) < 0.25f;
    }
  EXPECT_GT(good_left, 0.95 * total);
  EXPECT_GT(good_right, 0.95 * total);
  // Left of column 9 the true match lies outside the right image; the paths carry the shift in
  // from the right, as OpenCV's matcher finds it on a padded pair.
  int carried = 0, band = 0;
  for (int y = 10; y < 110; ++y)
    for (int x = 0; x < 9; ++x, ++band) carried += std::abs(match.disparity.at<float>(y, x) - 9.0f) < 0.5f;
  std::printf("%d of %d pixels left of the shift carry it\n", carried, band);
  EXPECT_GT(carried, 0.9 * band);  // 97% measured
}

// The two sweeps run on two threads and meet in the middle; the rows each completes differ with the
// thread count but the sums do not, so one thread and two give the same match to the bit.
TEST(SgbmMatcher, CensusModeMatchesTheSameOnOneThreadAndTwo) {
  const SlantedPair pair = VerticallySlantedTexture(10.0f, 0.03f);
  SgbmOptions sgbm;
  sgbm.mode = SgbmMode::kCensus;
  sgbm.num_disparities = 32;
  StereoMatch one, two;
  SgbmMatcher(sgbm, FeatureOptions(), true, 1, false).Match(pair.left, pair.right, one);
  SgbmMatcher(sgbm, FeatureOptions(), true, 2, false).Match(pair.left, pair.right, two);
  for (cv::Mat* m : {&one.disparity, &one.disparity_right, &two.disparity, &two.disparity_right}) cv::patchNaNs(*m, -1);
  EXPECT_EQ(cv::norm(one.disparity, two.disparity, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.disparity_right, two.disparity_right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(one.disparity > 0), one.disparity.total() / 2);
}

// The census mode keeps its volumes and path buffers from one frame to the next: a matcher that
// has matched another pair first gives what a fresh one gives.
TEST(SgbmMatcher, CensusModeReusedAcrossFramesMatchesAFreshMatcher) {
  const SlantedPair pair = VerticallySlantedTexture(10.0f, 0.03f);
  const SlantedPair other = VerticallySlantedTexture(20.0f, -0.02f);  // the same size, other disparities
  SgbmOptions sgbm;
  sgbm.mode = SgbmMode::kCensus;
  sgbm.num_disparities = 32;
  SgbmMatcher reused(sgbm, FeatureOptions(), true, 2, false);
  StereoMatch first, fresh, again;
  reused.Match(other.left, other.right, first);
  reused.Match(pair.left, pair.right, again);
  SgbmMatcher(sgbm, FeatureOptions(), true, 2, false).Match(pair.left, pair.right, fresh);
  for (cv::Mat* m : {&fresh.disparity, &fresh.disparity_right, &again.disparity, &again.disparity_right}) cv::patchNaNs(*m, -1);
  EXPECT_EQ(cv::norm(fresh.disparity, again.disparity, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fresh.disparity_right, again.disparity_right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(fresh.disparity > 0), fresh.disparity.total() / 2);
}

// A confidence without the cosine needs no feature maps, so the matcher skips them; the disparity
// is the same, and a mode that compares features still gets them.
TEST(SgbmMatcher, BuildsFeaturesOnlyForConfidencesThatCompareThem) {
  const auto [left, right] = ShiftedTexture(12);
  StereoOptions options;
  options.confidence.mode = ConfidenceMode::kAgreement;
  ASSERT_FALSE(NeedsFeatures(options.confidence));
  const StereoMatch plain = MakeStereoMatcher(options)->Match(left, right);
  EXPECT_TRUE(plain.left_features.Empty());
  EXPECT_TRUE(plain.right_features.Empty());
  EXPECT_FALSE(ComputeConfidence(plain, options.confidence, 1).empty());
  options.confidence.mode = ConfidenceMode::kCosine;
  const StereoMatch featured = MakeStereoMatcher(options)->Match(left, right);
  EXPECT_FALSE(featured.left_features.Empty());
  cv::Mat a = plain.disparity.clone(), b = featured.disparity.clone();
  cv::patchNaNs(a, -1);
  cv::patchNaNs(b, -1);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  options.confidence.mode = ConfidenceMode::kCombined;
  options.confidence.cosine_exponent = 0.1f;
  EXPECT_TRUE(NeedsFeatures(options.confidence));
  options.confidence.cosine_exponent = 0;
  EXPECT_FALSE(NeedsFeatures(options.confidence));
}

TEST(SgbmMatcher, RejectsMismatchedPairsAndBadOptions) {
  StereoOptions options;
  const auto matcher = MakeStereoMatcher(options);
  EXPECT_THROW(matcher->Match(cv::Mat(100, 120, CV_8U), cv::Mat(100, 121, CV_8U)), Error);
  EXPECT_THROW(matcher->Match(cv::Mat(100, 120, CV_8U), cv::Mat(100, 120, CV_8UC3)), Error);
  EXPECT_THROW(matcher->Match(cv::Mat(), cv::Mat()), Error);
  options.sgbm.num_disparities = 100;
  EXPECT_THROW(MakeStereoMatcher(options), Error);
  options = StereoOptions();
  options.features.window = 4;
  EXPECT_THROW(MakeStereoMatcher(options), Error);
  // Upper bounds: a frame's work stays bounded (100000 disparities or a 999 window ran for minutes).
  auto message = [](const StereoOptions& o) {
    try {
      MakeStereoMatcher(o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  options = StereoOptions();
  options.sgbm.num_disparities = 100000;
  EXPECT_EQ(message(options), "sgbm.num_disparities: expected a multiple of 16 in [16, 1024], got 100000");
  options.sgbm.num_disparities = 1024;  // control: the largest allowed
  EXPECT_EQ(message(options), "(accepted)");
  options = StereoOptions();
  options.features.window = 999;
  EXPECT_EQ(message(options), "features.window: expected an odd number in [1, 31], got 999");
  options.features.window = 31;
  EXPECT_EQ(message(options), "(accepted)");
  options = StereoOptions();
  options.sgbm.block_size = 99;
  EXPECT_EQ(message(options), "sgbm.block_size: expected an odd number in [1, 51], got 99");
  options = StereoOptions();
  options.sgbm.mode = SgbmMode::kCensus;
  options.sgbm.p2 = 5000;  // eight paths of it would overflow the 16-bit sums
  EXPECT_EQ(message(options), "sgbm.p2: census mode expects 1 ≤ p1 < p2 ≤ 1000, got p1 = 20, p2 = 5000");
  options.sgbm.p2 = 1000;
  EXPECT_EQ(message(options), "(accepted)");
}

}  // namespace
}  // namespace confmap
