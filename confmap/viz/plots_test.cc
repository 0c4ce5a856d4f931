#include "confmap/viz/plots.h"

#include <gtest/gtest.h>

#include "confmap/core/colormap.h"

namespace confmap {
namespace {

int CountColour(const cv::Mat& image, const cv::Vec3b& colour) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) n += image.at<cv::Vec3b>(y, x) == colour;
  return n;
}

TEST(Plots, TheHistogramsBarsGrowWithTheirCounts) {
  // 30 voxels at 0.9 (red end), 10 at 0.1 (violet end), none in between.
  std::vector<float> confidence(30, 0.9f);
  confidence.insert(confidence.end(), 10, 0.1f);
  confidence.push_back(NAN);  // not counted
  const cv::Mat plot = PlotConfidenceHistogram(confidence, 0.0f, 1.0f, 10, 800);
  const Rgb high = Vibgyor(0.95f, 0, 1), low = Vibgyor(0.15f, 0, 1), middle = Vibgyor(0.55f, 0, 1);
  const int high_pixels = CountColour(plot, {high[2], high[1], high[0]});
  const int low_pixels = CountColour(plot, {low[2], low[1], low[0]});
  EXPECT_GT(low_pixels, 0);
  EXPECT_NEAR(static_cast<double>(high_pixels) / low_pixels, 3.0, 0.2);
  EXPECT_EQ(CountColour(plot, {middle[2], middle[1], middle[0]}), 0);
}

TEST(Plots, TheSparsificationPlotDrawsAllThreeCurves) {
  SparsificationPlot plot;
  for (int i = 1; i <= 20; ++i) {
    plot.fractions.push_back(i / 20.0);
    plot.curve.push_back(0.004 + 0.004 * i / 20.0);
    plot.optimal.push_back(0.008 * i / 20.0);
  }
  plot.random = 0.008;
  const cv::Mat image = PlotSparsification(plot);
  EXPECT_EQ(image.cols, 800);
  EXPECT_GT(CountColour(image, {200, 80, 0}), 200);   // confidence
  EXPECT_GT(CountColour(image, {60, 160, 0}), 200);   // oracle
  EXPECT_GT(CountColour(image, {150, 150, 150}), 200);  // random
}

TEST(Plots, LinesAreDrawnInTheirColoursAndRiseAsTheirValues) {
  const std::vector<double> x = {0, 10, 20, 30};
  const cv::Mat image = PlotLines(x, {{"rising", {0.1, 0.4, 0.7, 0.9}, {200, 80, 0}}, {"flat", {0.5, 0.5, 0.5, 0.5}, {0, 120, 255}}},
                                  "path flown (m)", "share", 1.0);
  EXPECT_GT(CountColour(image, {200, 80, 0}), 200);
  // The rising line's pixels: higher (smaller row) towards the right.
  int left_row = -1, right_row = -1;
  for (int y = 0; y < image.rows; ++y) {
    if (image.at<cv::Vec3b>(y, image.cols / 8 + 5) == cv::Vec3b(200, 80, 0) && left_row < 0) left_row = y;
    if (image.at<cv::Vec3b>(y, image.cols * 7 / 8 - 5) == cv::Vec3b(200, 80, 0) && right_row < 0) right_row = y;
  }
  ASSERT_GE(left_row, 0);
  ASSERT_GE(right_row, 0);
  EXPECT_LT(right_row, left_row);
}

}  // namespace
}  // namespace confmap
