#include "confmap/stereo/features.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"

namespace confmap {

namespace {

cv::Mat GreyFloat(const cv::Mat& image) {
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 1)
    grey = image;
  else
    Fail("features: expected a grey or BGR image, got {} channels", image.channels());
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

// Copies the window samples around (x, y) of a padded image (pad = span radius) into out, minus
// `offset`.
inline void CopyWindow(const cv::Mat& padded, int x, int y, int window, int dilation, float offset, float* out) {
  for (int dy = 0; dy < window; ++dy) {
    const float* row = padded.ptr<float>(y + dy * dilation) + x;
    if (dilation == 1) {
      for (int dx = 0; dx < window; ++dx) *out++ = row[dx] - offset;
    } else {
      for (int dx = 0; dx < window; ++dx) *out++ = row[dx * dilation] - offset;
    }
  }
}

// Mean of the window samples around every pixel (a box filter when dilation = 1).
cv::Mat WindowMean(const cv::Mat& padded, cv::Size size, int window, int dilation) {
  cv::Mat mean(size, CV_32F, cv::Scalar(0));
  const float scale = 1.0f / static_cast<float>(window * window);
  for (int y = 0; y < size.height; ++y) {
    float* out = mean.ptr<float>(y);
    for (int dy = 0; dy < window; ++dy) {
      const float* row = padded.ptr<float>(y + dy * dilation);
      for (int dx = 0; dx < window; ++dx)
        for (int x = 0; x < size.width; ++x) out[x] += row[x + dx * dilation];
    }
    for (int x = 0; x < size.width; ++x) out[x] *= scale;
  }
  return mean;
}

inline void Normalise(float* v, int n) {
  float norm = 0;
  for (int i = 0; i < n; ++i) norm += v[i] * v[i];
  if (norm <= 1e-12f) {
    for (int i = 0; i < n; ++i) v[i] = 0;
    return;
  }
  const float scale = 1.0f / std::sqrt(norm);
  for (int i = 0; i < n; ++i) v[i] *= scale;
}

}  // namespace

int FeatureChannels(const FeatureOptions& options) {
  const int n = options.window * options.window;
  return options.kind == FeatureKind::kZeroMeanPatch ? n : 3 * n;
}

void ValidateFeatureOptions(const FeatureOptions& options) {
  // Upper bounds keep one frame's work bounded: a descriptor holds window² samples per pixel.
  if (options.window < 1 || options.window % 2 == 0 || options.window > 31)
    Fail("features.window: expected an odd number in [1, 31], got {}", options.window);
  if (options.stride < 1 || options.stride > 16) Fail("features.stride: expected a number in [1, 16], got {}", options.stride);
  if (options.dilation < 1 || options.dilation > 16)
    Fail("features.dilation: expected a number in [1, 16], got {}", options.dilation);
}

FeatureMap ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads) {
  FeatureMap map;
  ComputeFeatures(image, options, threads, map);
  return map;
}

void ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads, FeatureMap& map) {
  ValidateFeatureOptions(options);
  if (image.empty() || image.depth() != CV_8U) Fail("features: expected a non-empty 8-bit image");

  const int window = options.window, dilation = options.dilation, stride = options.stride;
  const int radius = (window / 2) * dilation;
  const int n = window * window;
  const cv::Mat grey = GreyFloat(image);
  cv::Mat padded;
  cv::copyMakeBorder(grey, padded, radius, radius, radius, radius, cv::BORDER_REPLICATE);
  cv::Mat mean;
  if (dilation == 1)
    cv::boxFilter(grey, mean, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  else
    mean = WindowMean(padded, grey.size(), window, dilation);
  cv::Mat gx, gy;
  if (options.kind == FeatureKind::kPatchGradient) {
    cv::Mat sx, sy;
    cv::Sobel(grey, sx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(grey, sy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(sx, gx, radius, radius, radius, radius, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(sy, gy, radius, radius, radius, radius, cv::BORDER_REPLICATE);
  }

  map.channels = FeatureChannels(options);
  map.stride = stride;
  const int width = (image.cols + stride - 1) / stride, height = (image.rows + stride - 1) / stride;
  map.data.create(height, width * map.channels, CV_32F);
  ParallelFor(height, threads, [&](std::size_t i) {
    const int y = static_cast<int>(i) * stride;
    float* out = map.data.ptr<float>(static_cast<int>(i));
    const float* mean_row = mean.ptr<float>(y);
    for (int j = 0; j < width; ++j, out += map.channels) {
      const int x = j * stride;
      CopyWindow(padded, x, y, window, dilation, mean_row[x], out);
      if (options.kind == FeatureKind::kPatchGradient) {
        CopyWindow(gx, x, y, window, dilation, 0.0f, out + n);
        CopyWindow(gy, x, y, window, dilation, 0.0f, out + 2 * n);
        Normalise(out, n);
        Normalise(out + n, n);
        Normalise(out + 2 * n, n);
      }
    }
  });
}

}  // namespace confmap
