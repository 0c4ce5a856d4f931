#include "confmap/tsdf/internal/local_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace confmap::internal {
namespace {

// The depth of the plane n·P = d seen by a pinhole camera: z = d / (n · ((u − cx)/f, (v − cy)/f, 1)).
cv::Mat SlantedPlane(int width, int height, double f) {
  cv::Mat depth(height, width, CV_32F);
  const double nx = 0.35, ny = -0.25, nz = 1.0, d = 2.0;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      depth.at<float>(v, u) = static_cast<float>(d / (nx * (u - width / 2.0) / f + ny * (v - height / 2.0) / f + nz));
  return depth;
}

TEST(LocalDepth, KeepsASlantedPlaneExactInsideTheImageAndAtItsBorder) {
  const cv::Mat depth = SlantedPlane(40, 30, 60.0);
  for (int radius : {1, 2}) {
    const LocalDepth local(depth, radius, 0.1f, 10.0f);
    for (int v = 0; v < depth.rows; ++v)
      for (int u = 0; u < depth.cols; ++u) {
        const float z = depth.at<float>(v, u);
        int pairs = -1;
        EXPECT_NEAR(local.At(u, v, z, &pairs), z, 2e-6f * z) << "radius " << radius << " at " << u << "," << v;
        const bool inside = u >= radius && v >= radius && u + radius < depth.cols && v + radius < depth.rows;
        if (inside) EXPECT_EQ(pairs, 2 * radius * (radius + 1)) << u << "," << v;
        else EXPECT_LT(pairs, 2 * radius * (radius + 1)) << u << "," << v;
      }
  }
}

// Noise averages out by the window's pair count, and depths across an edge, invalid depths and
// holes are left out; the control without the window keeps the pixel's own noise.
TEST(LocalDepth, AveragesNoiseAndLeavesOutPixelsAcrossAnEdgeOrInvalid) {
  cv::Mat depth = SlantedPlane(64, 48, 60.0);
  const cv::Mat truth = depth.clone();
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) += noise(rng);
  // A far wall in the right third, a hole and a too-near pixel beside the centre column.
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 43; u < depth.cols; ++u) depth.at<float>(v, u) = 6.0f;
  depth.at<float>(20, 21) = 0.0f;
  depth.at<float>(22, 22) = 0.05f;
  const LocalDepth window(depth, 1, 0.1f, 10.0f), none(depth, 0, 0.1f, 10.0f);
  double err_window = 0, err_none = 0;
  int n = 0;
  for (int v = 1; v + 1 < depth.rows; ++v)
    for (int u = 1; u < 42; ++u) {
      const float z = depth.at<float>(v, u), t = truth.at<float>(v, u);
      if (!(z > 0.1f)) continue;  // the hole and the too-near pixel have no surface of their own
      const float mean = window.At(u, v, z);
      ASSERT_TRUE(std::isfinite(mean)) << u << "," << v;
      err_window += (mean - t) * (mean - t);
      err_none += (none.At(u, v, z) - t) * (none.At(u, v, z) - t);
      ++n;
    }
  const double rms_window = std::sqrt(err_window / n), rms_none = std::sqrt(err_none / n);
  EXPECT_NEAR(rms_none, 0.01, 0.001);
  EXPECT_LT(rms_window, 0.6 * rms_none);  // nine pixels where all count: 1/3 of the noise
  // Beside the wall the window keeps to its own surface: the wall's 6 m never leaks in.
  int pairs = 0;
  EXPECT_NEAR(window.At(42, 10, depth.at<float>(10, 42), &pairs), truth.at<float>(10, 42), 0.03);
  EXPECT_EQ(pairs, 1);  // only the vertical pair: the other three reach into the wall
  // The hole and the too-near pixel take their mirrored partners out with them.
  EXPECT_EQ((window.At(21, 21, depth.at<float>(21, 21), &pairs), pairs), 2);
}

}  // namespace
}  // namespace confmap::internal
