#include "confmap/stereo/sgbm_matcher.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/eval/stereo_metrics.h"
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

// The real Middlebury Aloe pair shipped with opencv-doc, at full resolution (1282×1110).
class AloePair : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string dir = CONFMAP_OPENCV_SAMPLES_DIR;
    if (!std::filesystem::exists(dir + "/aloeL.jpg")) GTEST_SKIP() << "opencv-doc sample data not installed";
    left_ = cv::imread(dir + "/aloeL.jpg");
    right_ = cv::imread(dir + "/aloeR.jpg");
    gt_ = ReadGroundTruthDisparity(dir + "/aloeGT.png", 1.0);
  }
  cv::Mat left_, right_, gt_;
};

TEST_F(AloePair, DefaultSettingsMatchAccuratelyAndConfidenceRanksErrors) {
  StereoOptions options;
  options.sgbm.num_disparities = 224;  // the pair's ground truth reaches 211 px
  const StereoMatch match = MakeStereoMatcher(options)->Match(left_, right_);
  const cv::Mat confidence = ComputeConfidence(match, options.confidence, 0);
  const StereoMetrics m = EvaluateDisparity(match.disparity, confidence, gt_);
  std::printf("aloe default: epe %.3f bad2 %.4f bad2_est %.4f density %.4f auc %.5f auc_optimal %.5f ratio %.3f\n",
              m.epe, m.bad2, m.bad2_est, m.density, m.auc, m.auc_optimal, m.auc / m.auc_random);
  // Measured with OpenCV 4.6 SGBM_3WAY on the left-padded pair: bad-2 (est.) 3.0 %, density 86 %.
  EXPECT_LT(m.bad2_est, 0.035);
  EXPECT_GT(m.density, 0.84);
  EXPECT_LT(m.epe, 1.5);
  // The bar for the default confidence (measured 0.12).
  EXPECT_LE(m.auc / m.auc_random, 0.20);
  EXPECT_GE(m.auc, m.auc_optimal);

  // The paper's cosine alone stays available by name and, with these features, also clears the bar.
  ConfidenceOptions paper;
  paper.mode = EnumFromString<ConfidenceMode>("cosine", "test");
  const StereoMetrics p = EvaluateDisparity(match.disparity, ComputeConfidence(match, paper, 0), gt_);
  std::printf("aloe cosine only: auc %.5f ratio %.3f\n", p.auc, p.auc / p.auc_random);
  EXPECT_LE(p.auc / p.auc_random, 0.20);
  EXPECT_GT(p.auc, m.auc);  // the left-right term helps

  // Blank strip: where the match would leave the right image there is no confidence.
  int blank = 0;
  for (int y = 0; y < confidence.rows; ++y) blank += std::isnan(confidence.at<float>(y, 0)) ? 1 : 0;
  EXPECT_GT(blank, confidence.rows / 2);
}

TEST_F(AloePair, PaddingRaisesDensity) {
  StereoOptions options;
  options.sgbm.num_disparities = 224;
  options.sgbm.pad_left = false;
  const SgbmMatcher matcher(options.sgbm, options.features, false, 0);
  const StereoMetrics unpadded = EvaluateDisparity(matcher.MatchDisparity(left_, right_), cv::Mat(), gt_);
  // OpenCV never matches the leftmost num_disparities columns (17 % of this image).
  EXPECT_LT(unpadded.density, 0.80);
  EXPECT_GT(unpadded.density, 0.65);
}

}  // namespace
}  // namespace confmap
