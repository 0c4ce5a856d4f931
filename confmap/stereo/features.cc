#include "confmap/stereo/features.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"
#include "confmap/core/simd.h"

namespace confmap {

namespace {

// Mean of the window samples around every pixel of a padded image (pad = span radius).
void WindowMean(const cv::Mat& padded, cv::Size size, int window, int dilation, cv::Mat& mean) {
  mean.create(size, CV_32F);
  mean.setTo(0);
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
}

// One block of a planar feature row: channel (dy, dx) of feature pixel j is the sample
// src[y + dy·dilation][j·stride + dx·dilation] minus offset[j·stride] (or minus 0). With `norm`,
// also sums each pixel's squares into it, in channel order as a per-pixel loop would.
CONFMAP_ROW_KERNEL void WindowBlock(const cv::Mat& src, int y, int window, int dilation, int stride, int width,
                                    const float* __restrict offset, float* out, int plane, float* __restrict norm) {
  if (norm != nullptr)
    for (int j = 0; j < width; ++j) norm[j] = 0.0f;
  for (int dy = 0; dy < window; ++dy) {
    for (int dx = 0; dx < window; ++dx, out += plane) {
      const float* __restrict row = src.ptr<float>(y + dy * dilation) + dx * dilation;
      float* __restrict o = out;
      if (stride == 1 && offset != nullptr) {
        for (int j = 0; j < width; ++j) o[j] = row[j] - offset[j];
      } else if (stride == 1) {
        for (int j = 0; j < width; ++j) o[j] = row[j];
      } else {
        for (int j = 0; j < width; ++j) o[j] = row[j * stride] - (offset != nullptr ? offset[j * stride] : 0.0f);
      }
      if (norm != nullptr)
        for (int j = 0; j < width; ++j) norm[j] += o[j] * o[j];
    }
  }
}

// Scales each feature pixel's n channels of a planar block to unit length given their summed
// squares (zero where the block is flat).
CONFMAP_ROW_KERNEL void ScaleBlock(float* block, int n, int width, int plane, float* __restrict norm) {
  for (int j = 0; j < width; ++j) {  // written without a branch around the division, so that it vectorises
    const float inverse = 1.0f / std::sqrt(std::max(norm[j], 1e-12f));
    norm[j] = norm[j] <= 1e-12f ? 0.0f : inverse;
  }
  for (int c = 0; c < n; ++c) {
    float* __restrict v = block + static_cast<std::size_t>(c) * plane;
    for (int j = 0; j < width; ++j) v[j] *= norm[j];
  }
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

int FeatureMap::Width() const {
  if (rows != nullptr) return rows->width();
  return channels > 0 ? data.cols / channels : 0;
}

int FeatureMap::Height() const { return rows != nullptr ? rows->height() : data.rows; }

void FeatureRows::Reset(const cv::Mat& image, const FeatureOptions& options) {
  ValidateFeatureOptions(options);
  if (image.empty() || image.depth() != CV_8U) Fail("features: expected a non-empty 8-bit image");
  if (image.channels() != 1 && image.channels() != 3)
    Fail("features: expected a grey or BGR image, got {} channels", image.channels());
  options_ = options;
  const int window = options.window, dilation = options.dilation, stride = options.stride;
  const int radius = (window / 2) * dilation;
  channels_ = FeatureChannels(options);
  width_ = (image.cols + stride - 1) / stride;
  height_ = (image.rows + stride - 1) / stride;
  const cv::Mat* grey = &image;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
    grey = &grey_;
  }
  grey->convertTo(grey_float_, CV_32F);
  cv::copyMakeBorder(grey_float_, padded_, radius, radius, radius, radius, cv::BORDER_REPLICATE);
  if (dilation == 1)
    cv::boxFilter(grey_float_, mean_, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  else
    WindowMean(padded_, grey_float_.size(), window, dilation, mean_);
  if (options.kind == FeatureKind::kPatchGradient) {
    cv::Sobel(grey_float_, sobel_x_, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(grey_float_, sobel_y_, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(sobel_x_, gradient_x_, radius, radius, radius, radius, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(sobel_y_, gradient_y_, radius, radius, radius, radius, cv::BORDER_REPLICATE);
  }
}

void FeatureRows::PlanarRow(int i, float* out, int plane) const {
  const int window = options_.window, dilation = options_.dilation, stride = options_.stride;
  const int n = window * window, y = i * stride;
  if (options_.kind != FeatureKind::kPatchGradient) {
    WindowBlock(padded_, y, window, dilation, stride, width_, mean_.ptr<float>(y), out, plane, nullptr);
    return;
  }
  std::vector<float> norm(width_);
  const std::size_t block = static_cast<std::size_t>(n) * plane;
  const cv::Mat* sources[3] = {&padded_, &gradient_x_, &gradient_y_};
  for (int b = 0; b < 3; ++b) {
    WindowBlock(*sources[b], y, window, dilation, stride, width_, b == 0 ? mean_.ptr<float>(y) : nullptr,
                out + b * block, plane, norm.data());
    ScaleBlock(out + b * block, n, width_, plane, norm.data());
  }
}

void PrepareFeatureRows(const cv::Mat& image, const FeatureOptions& options, FeatureMap& out) {
  if (out.rows == nullptr || out.rows.use_count() > 1) out.rows = std::make_shared<FeatureRows>();
  out.rows->Reset(image, options);
  out.data.release();
  out.channels = out.rows->channels();
  out.stride = out.rows->stride();
}

FeatureMap ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads) {
  FeatureMap map;
  ComputeFeatures(image, options, threads, map);
  return map;
}

void ComputeFeatures(const cv::Mat& image, const FeatureOptions& options, int threads, FeatureMap& map) {
  FeatureRows rows;
  rows.Reset(image, options);
  const int width = rows.width(), channels = rows.channels();
  map.rows.reset();
  map.channels = channels;
  map.stride = rows.stride();
  map.data.create(rows.height(), width * channels, CV_32F);
  // Planar rows, each transposed into the map's pixel-major layout; a buffer per worker.
  const int workers = std::min(ResolveThreadCount(threads), std::max(rows.height(), 1));
  ParallelFor(workers, workers, [&](std::size_t worker) {
    std::vector<float> planar(static_cast<std::size_t>(channels) * width);
    for (int i = static_cast<int>(worker); i < rows.height(); i += workers) {
      rows.PlanarRow(i, planar.data(), width);
      float* out = map.data.ptr<float>(i);
      for (int j = 0; j < width; ++j)
        for (int c = 0; c < channels; ++c)
          out[static_cast<std::size_t>(j) * channels + c] = planar[static_cast<std::size_t>(c) * width + j];
    }
  });
}

}  // namespace confmap
