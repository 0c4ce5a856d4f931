#include "confmap/eval/stereo_metrics.h"

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"
#include "tests/support/real_data.h"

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
  EXPECT_DOUBLE_EQ(m.bad3, 2.0 / 5);      // missing + one over 3 px (3.0 is not over)
  EXPECT_DOUBLE_EQ(m.bad4, 2.0 / 5);      // missing + one over 4 px
  EXPECT_DOUBLE_EQ(m.bad3_est, 1.0 / 4);
  EXPECT_DOUBLE_EQ(m.bad2_est, 2.0 / 4);
  EXPECT_DOUBLE_EQ(m.auc_random, m.bad2_est);
  // Confidence ranks both good pixels first: a perfect ranking.
  EXPECT_NEAR(m.auc, m.auc_optimal, 1e-12);
  EXPECT_LT(m.auc, m.auc_random);
}

// A large sample of errors with a bad-3 rate near 0.23 (not on the 5 % grid), as a disparity against a
// constant ground truth, and the confidence built from the error by `rank`.
struct Bad3Sample {
  cv::Mat disparity, gt, oracle, random, inverted;
  double b3 = 0;  // counted here, not by the code under test
};

Bad3Sample MakeBad3Sample() {
  Bad3Sample s;
  const int rows = 400, cols = 500;
  s.gt = cv::Mat(rows, cols, CV_32F, cv::Scalar(20.0f));
  s.disparity.create(rows, cols, CV_32F);
  s.oracle.create(rows, cols, CV_32F);
  s.random.create(rows, cols, CV_32F);
  s.inverted.create(rows, cols, CV_32F);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::size_t bad = 0;
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const float error = unit(rng) < 0.23f ? 3.05f + 10.0f * unit(rng) : 2.95f * unit(rng);
      bad += error > 3.0f;
      s.disparity.at<float>(y, x) = 20.0f + (unit(rng) < 0.5f ? error : -error);
      s.oracle.at<float>(y, x) = -error;
      s.inverted.at<float>(y, x) = error;
      s.random.at<float>(y, x) = unit(rng);
    }
  s.b3 = static_cast<double>(bad) / (rows * cols);
  return s;
}

TEST(EvaluateDisparity, Bad3ProtocolMatchesTheClosedFormOptimum) {
  const Bad3Sample s = MakeBad3Sample();
  ASSERT_GT(s.b3, 0.2);
  ASSERT_LT(s.b3, 0.26);
  const double b3 = s.b3;
  const double optimal = b3 + (1 - b3) * std::log(1 - b3);  // Poggi et al., TPAMI 2021
  const StereoMetrics oracle = EvaluateDisparity(s.disparity, s.oracle, s.gt);
  EXPECT_NEAR(oracle.bad3_est, b3, 1e-12);
  EXPECT_NEAR(oracle.auc_bad3_optimal, optimal, 1e-12);
  EXPECT_NEAR(oracle.auc_bad3_random, b3, 1e-12);
  // The closed form integrates the optimal curve from density 0, the trapezoid from 0.05 over 20
  // points; the curve is 0 below density 1 − b3, so only the trapezoid's own error is left: under
  // 5e-4 for b3 up to 0.5 (3e-4 at b3 = 0.225).
  EXPECT_NEAR(oracle.auc_bad3, optimal, 5e-4);

  // A random ranking keeps the bad-3 rate flat at b3: area 0.95·b3 from density 0.05 to 1.
  const StereoMetrics random = EvaluateDisparity(s.disparity, s.random, s.gt);
  EXPECT_NEAR(random.auc_bad3, 0.95 * b3, 3e-3);
  EXPECT_GT(random.auc_bad3, 5 * optimal);

  // Most-wrong first: the curve starts at 1, well above the flat b3.
  const StereoMetrics inverted = EvaluateDisparity(s.disparity, s.inverted, s.gt);
  EXPECT_GT(inverted.auc_bad3, b3);
  EXPECT_GT(inverted.auc_bad3, 2 * random.auc_bad3);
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

std::string TempPng(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("confmap_" + name + "_" + std::to_string(::getpid()) + ".png"))
      .string();
}

int ValidPixels(const cv::Mat& gt) { return cv::countNonZero(gt == gt); }  // NaN != NaN

// The raw values in the real-file tests below were decoded from the files' bytes outside confmap
// (zlib-inflated PNG rows, PGM bytes after the header); the scales are those pairs.tsv lists.
TEST(ReadGroundTruthDisparity, RealThreeEqualChannelsReadAsTheGreyImage) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2003_cones/disp2.png");
  // Cones' disp2.png is stored grey; its three-channel copy is what Middlebury 2006 publishes.
  const std::string grey_path = testing::RealDataPath("stereo/mb2003_cones/disp2.png");
  const cv::Mat grey = ReadGroundTruthDisparity(grey_path, 4.0);
  ASSERT_EQ(grey.size(), cv::Size(450, 375));
  EXPECT_FLOAT_EQ(grey.at<float>(187, 225), 114 / 4.0f);
  EXPECT_FLOAT_EQ(grey.at<float>(0, 0), 68 / 4.0f);
  EXPECT_EQ(ValidPixels(grey), 163321);
  const cv::Mat raw = cv::imread(grey_path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.channels(), 1);
  cv::Mat rgb;
  cv::merge(std::vector<cv::Mat>{raw, raw, raw}, rgb);
  const std::string path = TempPng("gt_rgb");
  ASSERT_TRUE(cv::imwrite(path, rgb));
  ASSERT_EQ(cv::imread(path, cv::IMREAD_UNCHANGED).channels(), 3);
  const cv::Mat from_rgb = ReadGroundTruthDisparity(path, 4.0);
  std::filesystem::remove(path);
  ASSERT_EQ(from_rgb.size(), grey.size());
  EXPECT_EQ(ValidPixels(from_rgb), 163321);
  EXPECT_FLOAT_EQ(from_rgb.at<float>(187, 225), 114 / 4.0f);
  EXPECT_EQ(cv::norm(from_rgb, grey, cv::NORM_INF, grey == grey), 0.0);
}

TEST(ReadGroundTruthDisparity, ChannelsThatDifferFailNamingTheFile) {
  cv::Mat rgb(2, 3, CV_8UC3, cv::Scalar(40, 40, 40));
  rgb.at<cv::Vec3b>(1, 2) = cv::Vec3b(40, 41, 40);
  const std::string path = TempPng("gt_rgb_differ");
  ASSERT_TRUE(cv::imwrite(path, rgb));
  try {
    ReadGroundTruthDisparity(path, 1.0);
    ADD_FAILURE() << "accepted channels that differ";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find("channels that differ at 1 pixels (first at x=2 y=1)"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  std::filesystem::remove(path);
}

TEST(ReadGroundTruthDisparity, RealKitti16BitIsValueOver256AndSparse) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/kitti2015_000046/000046_10_disp_occ_0.png");
  const cv::Mat gt =
      ReadGroundTruthDisparity(testing::RealDataPath("stereo/kitti2015_000046/000046_10_disp_occ_0.png"), 256.0);
  ASSERT_EQ(gt.size(), cv::Size(1242, 375));
  EXPECT_FLOAT_EQ(gt.at<float>(250, 1000), 6522 / 256.0f);  // 25.48 px
  EXPECT_FLOAT_EQ(gt.at<float>(300, 805), 10533 / 256.0f);
  EXPECT_TRUE(std::isnan(gt.at<float>(300, 600)));          // raw 0: no LiDAR return
  EXPECT_EQ(ValidPixels(gt), 55068);                         // 11.8 % of the image
  double max_disparity = 0;
  cv::Mat finite = gt.clone();
  cv::patchNaNs(finite, 0);
  cv::minMaxLoc(finite, nullptr, &max_disparity);
  EXPECT_FLOAT_EQ(static_cast<float>(max_disparity), 16829 / 256.0f);  // 65.7 px, near the car at the bottom
}

TEST(ReadGroundTruthDisparity, RealMiddlebury2001Pgm) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2001_tsukuba/truedisp.row3.col3.pgm");
  const cv::Mat tsukuba =
      ReadGroundTruthDisparity(testing::RealDataPath("stereo/mb2001_tsukuba/truedisp.row3.col3.pgm"), 16.0);
  ASSERT_EQ(tsukuba.size(), cv::Size(384, 288));
  EXPECT_FLOAT_EQ(tsukuba.at<float>(144, 192), 128 / 16.0f);
  EXPECT_TRUE(std::isnan(tsukuba.at<float>(100, 17)));  // the unlabelled 18-px border
  EXPECT_FLOAT_EQ(tsukuba.at<float>(100, 18), 80 / 16.0f);
  EXPECT_EQ(ValidPixels(tsukuba), 87696);

  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2001_venus/disp2.pgm");
  const cv::Mat venus = ReadGroundTruthDisparity(testing::RealDataPath("stereo/mb2001_venus/disp2.pgm"), 8.0);
  ASSERT_EQ(venus.size(), cv::Size(434, 383));
  EXPECT_FLOAT_EQ(venus.at<float>(200, 200), 50 / 8.0f);
  EXPECT_EQ(ValidPixels(venus), 434 * 383);  // dense

  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2001_barn1/disp2.pgm");
  const cv::Mat barn = ReadGroundTruthDisparity(testing::RealDataPath("stereo/mb2001_barn1/disp2.pgm"), 8.0);
  ASSERT_EQ(barn.size(), cv::Size(432, 381));
  EXPECT_FLOAT_EQ(barn.at<float>(200, 200), 35 / 8.0f);
  EXPECT_EQ(ValidPixels(barn), 432 * 381);
}

}  // namespace
}  // namespace confmap
