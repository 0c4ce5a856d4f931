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
  StereoOptions options;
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
}

}  // namespace
}  // namespace confmap
