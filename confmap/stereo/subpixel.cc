#include "confmap/stereo/subpixel.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"

namespace confmap {

void RefineDisparity(const cv::Mat& left_grey, const cv::Mat& right_grey, int radius, int iterations, cv::Mat& disparity) {
  if (radius <= 0 || iterations <= 0) return;
  if (left_grey.type() != CV_8U || right_grey.type() != CV_8U || left_grey.size() != right_grey.size() ||
      disparity.type() != CV_32F || disparity.size() != left_grey.size())
    Fail("subpixel refinement: expected an 8-bit grey pair and a float disparity of its size");
  cv::Mat left, right, gradient;
  left_grey.convertTo(left, CV_32F);
  right_grey.convertTo(right, CV_32F);
  cv::Sobel(right, gradient, CV_32F, 1, 0, 3, 1.0 / 8.0);  // ∂R/∂x, intensity per pixel
  const cv::Size window(2 * radius + 1, 2 * radius + 1);
  const int rows = disparity.rows, cols = disparity.cols;
  cv::Mat map_x(rows, cols, CV_32F), map_y(rows, cols, CV_32F), valid(rows, cols, CV_32F);
  for (int y = 0; y < rows; ++y) map_y.row(y).setTo(static_cast<float>(y));
  cv::Mat warped, warped_gradient, residual, gr, gg, sum_gr, sum_gg, sum_g, sum_r, count, d_lo, d_hi;
  const cv::Mat kernel = cv::Mat::ones(window, CV_8U);
  for (int it = 0; it < iterations; ++it) {
    for (int y = 0; y < rows; ++y) {
      const float* d = disparity.ptr<float>(y);
      float *mx = map_x.ptr<float>(y), *ok = valid.ptr<float>(y);
      for (int x = 0; x < cols; ++x) {
        const float xr = x - d[x];
        const bool inside = std::isfinite(d[x]) && xr >= 1.0f && xr <= cols - 2.0f;
        mx[x] = inside ? xr : -10.0f, ok[x] = inside ? 1.0f : 0.0f;
      }
    }
    // Only windows whose disparities stay within a pixel are one surface: a window across an
    // occlusion edge aligns the nearer surface's texture, not the pixel's.
    cv::Mat d_filled = disparity.clone();
    d_filled.setTo(0, valid == 0);
    cv::erode(d_filled, d_lo, kernel);
    cv::dilate(d_filled, d_hi, kernel);
    cv::remap(right, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(gradient, warped_gradient, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    // L − R(x − d − δ) ≈ (L − R(x − d)) + δ·g, so δ = −Σ g·r / Σ g² over the window, with r and g
    // less their window means: a brightness offset between the cameras is no shift.
    residual = (left - warped).mul(valid);
    warped_gradient = warped_gradient.mul(valid);
    cv::multiply(warped_gradient, residual, gr);
    cv::multiply(warped_gradient, warped_gradient, gg);
    auto box = [&](const cv::Mat& in, cv::Mat& out) {
      cv::boxFilter(in, out, CV_32F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    };
    box(gr, sum_gr), box(gg, sum_gg), box(warped_gradient, sum_g), box(residual, sum_r), box(valid, count);
    for (int y = 0; y < rows; ++y) {
      float* d = disparity.ptr<float>(y);
      const float *a = sum_gr.ptr<float>(y), *b = sum_gg.ptr<float>(y), *g = sum_g.ptr<float>(y), *r = sum_r.ptr<float>(y);
      const float *n = count.ptr<float>(y), *ok = valid.ptr<float>(y), *lo = d_lo.ptr<float>(y), *hi = d_hi.ptr<float>(y);
      const float full = static_cast<float>(window.area());
      for (int x = 0; x < cols; ++x) {
        if (ok[x] == 0.0f || n[x] < full || hi[x] - lo[x] > 1.0f) continue;
        const float num = a[x] - g[x] * r[x] / n[x], den = b[x] - g[x] * g[x] / n[x];
        if (!(den > n[x])) continue;  // texture floor: a mean squared gradient of one grey level per pixel
        const float step = -num / den;
        if (std::abs(step) <= 0.5f) d[x] += step;
      }
    }
  }
}

}  // namespace confmap
