#include "confmap/pipeline/depth_input.h"

#include <algorithm>
#include <cmath>

#include "confmap/core/error.h"

namespace confmap {

cv::Mat DepthInMetres(const cv::Mat& depth, const std::string& what, DepthInputCounts& counts) {
  if (depth.channels() != 1 || (depth.depth() != CV_32F && depth.depth() != CV_16U))
    Fail("{}: depth must be 32-bit float metres (32FC1) or 16-bit millimetres (16UC1), got OpenCV type {}", what,
         depth.type());
  cv::Mat metres(depth.size(), CV_32F);
  if (depth.depth() == CV_16U) {
    depth.convertTo(metres, CV_32F, 1e-3);
    return metres;
  }
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    float* out = metres.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const float z = in[c];
      const bool valid = std::isfinite(z) && z >= 0.0f;
      if (!valid) ++counts.invalid_depth_pixels;
      out[c] = valid ? z : 0.0f;
    }
  }
  return metres;
}

cv::Mat ConfidenceToUnit(const cv::Mat& confidence, ConfidenceConvention convention, const std::string& what,
                         DepthInputCounts& counts) {
  if (confidence.type() != CV_32FC1)
    Fail("{}: confidence must be 32-bit float (32FC1), got OpenCV type {}", what, confidence.type());
  const float top = convention == ConfidenceConvention::kZed ? 100.0f : 1.0f;
  cv::Mat unit(confidence.size(), CV_32F);
  for (int r = 0; r < confidence.rows; ++r) {
    const float* in = confidence.ptr<float>(r);
    float* out = unit.ptr<float>(r);
    for (int c = 0; c < confidence.cols; ++c) {
      float v = in[c];
      if (std::isnan(v)) {
        ++counts.invalid_confidence_pixels;
        out[c] = 0.0f;
        continue;
      }
      if (v < 0.0f || v > top) ++counts.out_of_range_confidence;
      v = std::clamp(v, 0.0f, top);
      out[c] = convention == ConfidenceConvention::kZed ? 1.0f - v / 100.0f : v;
    }
  }
  return unit;
}

cv::Mat DepthConsistencyConfidence(const cv::Mat& depth, float relative) {
  if (depth.type() != CV_32FC1) Fail("depth consistency: expected metres as 32-bit float, got OpenCV type {}", depth.type());
  cv::Mat confidence(depth.size(), CV_32F, cv::Scalar(0));
  float window[9];
  for (int r = 0; r < depth.rows; ++r) {
    float* out = confidence.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const float z = depth.at<float>(r, c);
      if (!(z > 0.0f)) continue;
      int n = 0;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if (rr < 0 || cc < 0 || rr >= depth.rows || cc >= depth.cols) continue;
          const float zn = depth.at<float>(rr, cc);
          if (zn > 0.0f) window[n++] = zn;
        }
      if (n < 5) continue;  // half the 3×3 neighbourhood (and the pixel) missing: an island
      std::nth_element(window, window + n / 2, window + n);
      const float ratio = (z - window[n / 2]) / (relative * z);
      out[c] = 1.0f / (1.0f + ratio * ratio);
    }
  }
  return confidence;
}

}  // namespace confmap
