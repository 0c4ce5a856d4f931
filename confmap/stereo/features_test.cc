#include "confmap/stereo/features.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

TEST(ComputeFeatures, ZeroMeanPatchHoldsTheWindowMinusItsMean) {
  cv::Mat image(6, 7, CV_8U);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 7; ++x) image.at<uint8_t>(y, x) = static_cast<uint8_t>(10 * y + x);
  FeatureOptions options;
  options.kind = FeatureKind::kZeroMeanPatch;
  options.window = 3;
  options.dilation = 2;
  const FeatureMap map = ComputeFeatures(image, options, 1);
  ASSERT_EQ(map.channels, 9);
  ASSERT_EQ(map.Width(), 7);
  ASSERT_EQ(map.Height(), 6);
  // Pixel (x=3, y=2): samples at x ∈ {1,3,5}, y ∈ {0,2,4}; mean = 10·2 + 3 = 23.
  const float* f = map.Pixel(2, 3);
  EXPECT_FLOAT_EQ(f[0], (10 * 0 + 1) - 23.0f);
  EXPECT_FLOAT_EQ(f[4], 0.0f);
  EXPECT_FLOAT_EQ(f[8], (10 * 4 + 5) - 23.0f);
  // At the border the edge is replicated: pixel (0, 0) samples x, y ∈ {0, 0, 2}, mean 66 / 9.
  EXPECT_FLOAT_EQ(map.Pixel(0, 0)[0], 0.0f - 66.0f / 9.0f);
  EXPECT_FLOAT_EQ(map.Pixel(0, 0)[8], 22.0f - 66.0f / 9.0f);
}

TEST(ComputeFeatures, PatchGradientBlocksAreUnitLengthAndStrideSubsamples) {
  cv::Mat image(20, 30, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  FeatureOptions options;  // patch_gradient, window 5, dilation 3
  options.stride = 4;
  const FeatureMap map = ComputeFeatures(image, options, 2);
  EXPECT_EQ(map.channels, 75);
  EXPECT_EQ(map.stride, 4);
  EXPECT_EQ(map.Width(), 8);   // ceil(30 / 4)
  EXPECT_EQ(map.Height(), 5);  // ceil(20 / 4)
  const float* f = map.Pixel(2, 3);
  for (int block = 0; block < 3; ++block) {
    double norm = 0;
    for (int c = 0; c < 25; ++c) norm += f[block * 25 + c] * f[block * 25 + c];
    EXPECT_NEAR(norm, 1.0, 1e-5) << block;
  }
}

TEST(ComputeFeatures, RejectsBadOptions) {
  cv::Mat image(8, 8, CV_8U, cv::Scalar(0));
  FeatureOptions options;
  options.window = 4;
  EXPECT_THROW(ComputeFeatures(image, options, 1), Error);
  options = FeatureOptions();
  options.stride = 0;
  EXPECT_THROW(ComputeFeatures(image, options, 1), Error);
  EXPECT_THROW(ComputeFeatures(cv::Mat(8, 8, CV_32F), FeatureOptions(), 1), Error);
}

}  // namespace
}  // namespace confmap
