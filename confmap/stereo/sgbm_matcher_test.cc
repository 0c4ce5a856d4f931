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
}

}  // namespace
}  // namespace confmap
