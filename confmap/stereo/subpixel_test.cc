#include "confmap/stereo/subpixel.h"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace confmap {
namespace {

// A smooth random texture and its copy shifted by a known fractional disparity, 12 grey levels
// brighter (a camera pair differs in gain and offset).
struct ShiftedPair {
  cv::Mat left, right;
  double disparity;
};

ShiftedPair MakePair(double disparity) {
  cv::Mat noise(120, 200, CV_32F);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 30, 220, cv::NORM_MINMAX);
  // L(x) = R(x − d): the right image holds the left one's texture d pixels to the left.
  cv::Mat map_x(noise.size(), CV_32F), map_y(noise.size(), CV_32F);
  for (int y = 0; y < noise.rows; ++y)
    for (int x = 0; x < noise.cols; ++x) map_x.at<float>(y, x) = static_cast<float>(x + disparity), map_y.at<float>(y, x) = y;
  cv::Mat shifted;
  cv::remap(noise, shifted, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  ShiftedPair pair;
  noise.convertTo(pair.left, CV_8U);
  shifted.convertTo(pair.right, CV_8U, 1.0, 12.0);
  pair.disparity = disparity;
  return pair;
}

double MeanError(const cv::Mat& disparity, double truth) {
  double sum = 0;
  int n = 0;
  for (int y = 10; y < disparity.rows - 10; ++y)
    for (int x = 20; x < disparity.cols - 20; ++x) sum += std::abs(disparity.at<float>(y, x) - truth), ++n;
  return sum / n;
}

TEST(RefineDisparity, PullsWholePixelDisparitiesToTheFractionalShift) {
  for (double truth : {7.3, 12.75}) {
    const ShiftedPair pair = MakePair(truth);
    cv::Mat refined(pair.left.size(), CV_32F, cv::Scalar(std::round(truth)));
    cv::Mat untouched = refined.clone();
    RefineDisparity(pair.left, pair.right, 3, 2, refined);
    RefineDisparity(pair.left, pair.right, 0, 2, untouched);  // control: radius 0 leaves it as it is
    EXPECT_LT(MeanError(refined, truth), 0.05) << truth;  // measured 0.037 and 0.035, from 0.3 and 0.25
    EXPECT_NEAR(MeanError(untouched, truth), std::abs(truth - std::round(truth)), 1e-6) << truth;
  }
}

TEST(RefineDisparity, LeavesMissingDisparitiesAndTexturelessWindowsAlone) {
  const ShiftedPair pair = MakePair(5.4);
  cv::Mat disparity(pair.left.size(), CV_32F, cv::Scalar(5.0));
  disparity.at<float>(60, 100) = NAN;
  cv::Mat flat_left(pair.left.size(), CV_8U, cv::Scalar(128)), flat_right = flat_left.clone();
  cv::Mat flat = disparity.clone();
  RefineDisparity(pair.left, pair.right, 3, 2, disparity);
  RefineDisparity(flat_left, flat_right, 3, 2, flat);
  EXPECT_TRUE(std::isnan(disparity.at<float>(60, 100)));
  EXPECT_FLOAT_EQ(flat.at<float>(60, 60), 5.0f);
  EXPECT_THROW(RefineDisparity(pair.left, pair.right, 3, 2, flat_left), std::exception);
}

}  // namespace
}  // namespace confmap
