#include "confmap/eval/stereo_metrics.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"

namespace confmap {
namespace {

TEST(EvaluateDisparity, RatesFollowTheirDefinitions) {
  const float nan = std::nanf("");
  // Ground truth: 5 valid pixels, 1 unknown.
  cv::Mat gt = (cv::Mat_<float>(1, 6) << 10, 10, 10, 10, 10, nan);
  cv::Mat d = (cv::Mat_<float>(1, 6) << 10.5f, 13.0f, 15.0f, nan, 10.0f, 3.0f);
  cv::Mat c = (cv::Mat_<float>(1, 6) << 0.9f, 0.1f, 0.2f, 0.5f, 0.8f, 0.0f);
  const StereoMetrics m = EvaluateDisparity(d, c, gt);
  EXPECT_EQ(m.gt_pixels, 5u);
  EXPECT_EQ(m.estimated_pixels, 4u);
  EXPECT_DOUBLE_EQ(m.density, 0.8);
  EXPECT_NEAR(m.epe, (0.5 + 3 + 5 + 0) / 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.bad2, 3.0 / 5);      // missing + two over 2 px
  EXPECT_DOUBLE_EQ(m.bad4, 2.0 / 5);      // missing + one over 4 px
  EXPECT_DOUBLE_EQ(m.bad2_est, 2.0 / 4);
  EXPECT_DOUBLE_EQ(m.auc_random, m.bad2_est);
  // Confidence ranks both good pixels first: a perfect ranking.
  EXPECT_NEAR(m.auc, m.auc_optimal, 1e-12);
  EXPECT_LT(m.auc, m.auc_random);
}

TEST(ReadGroundTruthDisparity, ScalesAndMarksZeroUnknown) {
  cv::Mat png = (cv::Mat_<uint16_t>(1, 3) << 0, 256, 1000);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("confmap_gt_" + std::to_string(::getpid()) + ".png")).string();
  cv::imwrite(path, png);
  const cv::Mat gt = ReadGroundTruthDisparity(path, 256.0);
  std::filesystem::remove(path);
  EXPECT_TRUE(std::isnan(gt.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(gt.at<float>(0, 1), 1.0f);
  EXPECT_FLOAT_EQ(gt.at<float>(0, 2), 1000.0f / 256.0f);
  EXPECT_THROW(ReadGroundTruthDisparity(path, 1.0), Error);
  EXPECT_THROW(EvaluateDisparity(cv::Mat(2, 2, CV_32F), cv::Mat(), cv::Mat(2, 3, CV_32F)), Error);
}

}  // namespace
}  // namespace confmap
