// The SGBM matcher and the confidence scored on the real Middlebury Aloe pair: the stereo stage
// held to ground truth through the metrics this stage owns.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "confmap/eval/stereo_metrics.h"
#include "confmap/stereo/sgbm_matcher.h"
#include "confmap/stereo/stereo.h"

namespace confmap {
namespace {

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

TEST_F(AloePair, QualityPresetMatchesAccuratelyAndItsConfidenceRanksErrors) {
  StereoOptions options;  // the quality preset: OpenCV's 3-way SGBM with the combined confidence
  options.sgbm.mode = SgbmMode::kThreeWay;
  options.confidence.cosine_exponent = 0.1f;
  options.sgbm.num_disparities = 224;  // the pair's ground truth reaches 211 px
  const StereoMatch match = MakeStereoMatcher(options)->Match(left_, right_);
  const cv::Mat confidence = ComputeConfidence(match, options.confidence, 0);
  const StereoMetrics m = EvaluateDisparity(match.disparity, confidence, gt_);
  std::printf("aloe quality: epe %.3f bad2 %.4f bad2_est %.4f density %.4f auc %.5f auc_optimal %.5f ratio %.3f\n",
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

// The left padding gives OpenCV's matcher the leftmost num_disparities columns it never matches
// otherwise (17 % of this image): the padded pair is denser by about that share, and as accurate.
// The unpadded matcher is the control.
TEST_F(AloePair, PaddingRaisesDensity) {
  StereoOptions options;
  options.sgbm.mode = SgbmMode::kThreeWay;  // OpenCV's; census matches every column anyway
  options.sgbm.num_disparities = 224;
  options.sgbm.pad_left = false;
  const SgbmMatcher unpadded_matcher(options.sgbm, options.features, false, 0);
  const StereoMetrics unpadded = EvaluateDisparity(unpadded_matcher.MatchDisparity(left_, right_), cv::Mat(), gt_);
  options.sgbm.pad_left = true;
  const SgbmMatcher padded_matcher(options.sgbm, options.features, false, 0);
  const StereoMetrics padded = EvaluateDisparity(padded_matcher.MatchDisparity(left_, right_), cv::Mat(), gt_);
  std::printf("aloe density: unpadded %.4f, padded %.4f; bad-2 (est.) %.4f, %.4f\n", unpadded.density, padded.density,
              unpadded.bad2_est, padded.bad2_est);
  EXPECT_LT(unpadded.density, 0.80);
  EXPECT_GT(unpadded.density, 0.65);
  EXPECT_GT(padded.density, unpadded.density + 0.08);
  EXPECT_LT(padded.bad2_est, unpadded.bad2_est + 0.01);
}

}  // namespace
}  // namespace confmap
