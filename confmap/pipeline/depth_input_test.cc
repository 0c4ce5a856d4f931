#include "confmap/pipeline/depth_input.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

// 16UC1 is millimetres with 0 = none; 32FC1 is metres, and what is not a depth (NaN, inf, < 0)
// becomes none and is counted.
TEST(DepthInput, ConvertsMillimetresAndMetresAndCountsWhatIsNotADepth) {
  DepthInputCounts counts;
  cv::Mat mm(2, 2, CV_16U);
  mm.at<uint16_t>(0, 0) = 1500, mm.at<uint16_t>(0, 1) = 0, mm.at<uint16_t>(1, 0) = 65535, mm.at<uint16_t>(1, 1) = 1;
  const cv::Mat a = DepthInMetres(mm, "a", counts);
  EXPECT_FLOAT_EQ(a.at<float>(0, 0), 1.5f);
  EXPECT_FLOAT_EQ(a.at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(a.at<float>(1, 0), 65.535f);
  EXPECT_FLOAT_EQ(a.at<float>(1, 1), 0.001f);
  EXPECT_EQ(counts.invalid_depth_pixels, 0);

  cv::Mat m(1, 4, CV_32F);
  m.at<float>(0, 0) = 2.25f, m.at<float>(0, 1) = NAN, m.at<float>(0, 2) = INFINITY, m.at<float>(0, 3) = -1.0f;
  const cv::Mat b = DepthInMetres(m, "b", counts);
  EXPECT_FLOAT_EQ(b.at<float>(0, 0), 2.25f);
  for (int c = 1; c < 4; ++c) EXPECT_EQ(b.at<float>(0, c), 0.0f);
  EXPECT_EQ(counts.invalid_depth_pixels, 3);

  try {
    DepthInMetres(cv::Mat(2, 2, CV_8U, cv::Scalar(1)), "/depth/image", counts);
    FAIL() << "8-bit depth accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/depth/image: depth must be"), std::string::npos) << e.what();
  }
}

// The ZED map v (0–100, lower = more confident) is the unit confidence 1 − v/100: a ZED image made
// from a unit one converts back to it. Values outside the range are clamped and counted.
TEST(DepthInput, ZedConfidenceIsItsUnitEquivalent) {
  cv::Mat unit(3, 50, CV_32F), zed(3, 50, CV_32F);
  for (int i = 0; i < unit.rows * unit.cols; ++i) {
    unit.at<float>(i) = (i % 17) / 16.0f;
    zed.at<float>(i) = 100.0f * (1.0f - unit.at<float>(i));
  }
  DepthInputCounts counts;
  const cv::Mat from_zed = ConfidenceToUnit(zed, ConfidenceConvention::kZed, "zed", counts);
  const cv::Mat from_unit = ConfidenceToUnit(unit, ConfidenceConvention::kUnit, "unit", counts);
  EXPECT_LT(cv::norm(from_zed, from_unit, cv::NORM_INF), 1e-5);
  EXPECT_LT(cv::norm(from_unit, unit, cv::NORM_INF), 1e-7);
  EXPECT_EQ(counts.out_of_range_confidence, 0);
  // Control: read under the wrong convention the same image means something else.
  EXPECT_GT(cv::norm(ConfidenceToUnit(zed, ConfidenceConvention::kUnit, "zed", counts), from_unit, cv::NORM_INF), 0.5);
  EXPECT_GT(counts.out_of_range_confidence, 0);

  cv::Mat odd(1, 3, CV_32F);
  odd.at<float>(0, 0) = -5.0f, odd.at<float>(0, 1) = 140.0f, odd.at<float>(0, 2) = NAN;
  DepthInputCounts odd_counts;
  const cv::Mat c = ConfidenceToUnit(odd, ConfidenceConvention::kZed, "odd", odd_counts);
  EXPECT_FLOAT_EQ(c.at<float>(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(c.at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(c.at<float>(0, 2), 0.0f);
  EXPECT_EQ(odd_counts.out_of_range_confidence, 2);
  EXPECT_EQ(odd_counts.invalid_confidence_pixels, 1);
  EXPECT_THROW(ConfidenceToUnit(cv::Mat(2, 2, CV_8U), ConfidenceConvention::kUnit, "u8", odd_counts), Error);
}

// On a tilted plane every pixel agrees with its neighbours (confidence near 1); a flying pixel
// 10 % off the surface gets little, and so does an island of depth. Control: the same pixel
// without the offset is as confident as its neighbours.
TEST(DepthInput, ConsistencyStandInMarksFlyingPixelsAndIslands) {
  cv::Mat plane(40, 40, CV_32F);
  for (int r = 0; r < plane.rows; ++r)
    for (int c = 0; c < plane.cols; ++c) plane.at<float>(r, c) = 2.0f + 0.002f * c + 0.001f * r;
  const cv::Mat clean = DepthConsistencyConfidence(plane);
  cv::Mat flying = plane.clone();
  flying.at<float>(20, 20) *= 1.1f;
  const cv::Mat marked = DepthConsistencyConfidence(flying);
  EXPECT_GT(clean.at<float>(20, 20), 0.95f);
  EXPECT_GT(clean.at<float>(10, 30), 0.95f);
  EXPECT_LT(marked.at<float>(20, 20), 0.05f);
  EXPECT_GT(marked.at<float>(20, 21), 0.95f);  // the median ignores the one outlier

  cv::Mat island(20, 20, CV_32F, cv::Scalar(0));
  island.at<float>(10, 10) = 1.0f, island.at<float>(10, 11) = 1.0f;
  EXPECT_EQ(DepthConsistencyConfidence(island).at<float>(10, 10), 0.0f);
  EXPECT_EQ(DepthConsistencyConfidence(island).at<float>(0, 0), 0.0f);
}

}  // namespace
}  // namespace confmap
