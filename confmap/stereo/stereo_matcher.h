// Stereo matching behind one interface. Owns: what a matcher hands back for a rectified pair (the
// disparity of every left pixel, the left/right feature maps it compared, optionally the right
// view's disparity), the matcher options and the factory that builds a matcher from them.
// Does not own: the confidence computed from the features (confidence.h), depth (depth.h),
// calibration and rectification (calibration.h, rectifier.h), anything about maps.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/options.h"

namespace confmap {

// A dense feature map: `channels` floats per feature pixel, interleaved (pixel-major), so row r of
// `data` (CV_32F, rows = ceil(H/stride), cols = ceil(W/stride)·channels) holds feature pixels
// (r, 0..) back to back. Feature pixel (i, j) describes image pixel (stride·j, stride·i); the
// pixel-major layout keeps the C floats compared by the confidence contiguous, which vectorises.
//
// A classical matcher may hand over `rows` instead of `data`: what computes each row of its
// handcrafted features (features.h). At 720×540 the default 75-channel map is 117 MB an image;
// the confidence then builds every row where it needs it, in cache, rather than reading both maps
// back from memory. Copies of a map share its `rows`.
class FeatureRows;

struct FeatureMap {
  cv::Mat data;  // empty when `rows` is set
  int channels = 0;
  int stride = 1;
  std::shared_ptr<FeatureRows> rows;

  int Width() const;
  int Height() const;
  // Materialised maps only (`data`).
  const float* Pixel(int row, int col) const { return data.ptr<float>(row) + static_cast<std::size_t>(col) * channels; }
  bool Empty() const { return (data.empty() && rows == nullptr) || channels <= 0; }
};

// What a matcher returns for a rectified pair. Disparities are in pixels of the input image,
// left-view convention (left pixel x matches right pixel x − d); invalid = NaN.
struct StereoMatch {
  cv::Mat disparity;        // CV_32F, size of the left image
  cv::Mat disparity_right;  // CV_32F right-view disparity (right x matches left x + d), or empty
  FeatureMap left_features, right_features;
  double matcher_ms = 0;   // the matcher's own time: matching (both views if computed) + features
  double features_ms = 0;  // the part of matcher_ms spent building the feature maps
};

// OpenCV's StereoSGBM modes, and confmap's own census SGM (census_sgm.h): one pass over one cost
// volume for both views, eight symmetric paths.
enum class SgbmMode { kSgbm, kHh, kThreeWay, kHh4, kCensus };
enum class FeatureKind { kZeroMeanPatch, kPatchGradient };

template <>
struct EnumNames<SgbmMode> {
  static const std::vector<std::pair<SgbmMode, std::string>>& Get();
};
template <>
struct EnumNames<FeatureKind> {
  static const std::vector<std::pair<FeatureKind, std::string>>& Get();
};

struct SgbmOptions {
  int num_disparities = 128;         // pixels, multiple of 16; the search range is [0, num_disparities)
  int block_size = 5;                // odd, pixels; census mode uses its fixed 9×7 window
  int p1 = 0;                        // smoothness penalty; 0 = 8·channels·block_size² (census: 20)
  int p2 = 0;                        // 0 = 32·channels·block_size² (census: 240)
  int uniqueness = -1;               // percent; -1 = 10 for OpenCV's modes, 7 for census
  int speckle_window = 100;          // pixels; 0 disables speckle filtering
  int speckle_range = 2;             // pixels of disparity
  int disp12_max_diff = -1;          // OpenCV's internal left-right check; -1 disables it
  SgbmMode mode = SgbmMode::kCensus;  // the realtime preset's; quality: 3way (pipeline/presets.h)
  bool pad_left = true;              // pad the pair by num_disparities columns on the left so the
                                     // leftmost columns get matched (OpenCV leaves them invalid)
  // Also run the matcher on the upside-down pair and average the two where they agree within a
  // pixel. OpenCV's single-pass modes aggregate vertical paths from above only, so on a surface
  // whose disparity changes down the image (a floor, a road) every match lags the rows above it;
  // the flipped run lags the other way. Costs a second matching per view (docs/benchmarks.md).
  bool bidirectional = true;
  // Census mode: σ in pixels of a Gaussian blur of both views before the census transform; 0 = none.
  // Keeps noisy low-contrast views (turbid water) matched and tidy (docs/benchmarks.md, "Presets").
  float census_smoothing = 0.7f;
};

template <class V>
void VisitFields(V& v, SgbmOptions& o) {
  v("num_disparities", o.num_disparities);
  v("block_size", o.block_size);
  v("p1", o.p1);
  v("p2", o.p2);
  v("uniqueness", o.uniqueness);
  v("speckle_window", o.speckle_window);
  v("speckle_range", o.speckle_range);
  v("disp12_max_diff", o.disp12_max_diff);
  v("mode", o.mode);
  v("pad_left", o.pad_left);
  v("bidirectional", o.bidirectional);
  v("census_smoothing", o.census_smoothing);
}

// Handcrafted dense features for the confidence of classical matchers (computed on grey levels).
// The defaults gave the lowest sparsification AUC on the Middlebury Aloe pair (see confidence.h).
struct FeatureOptions {
  FeatureKind kind = FeatureKind::kPatchGradient;  // grey + gradient blocks; kZeroMeanPatch: cosine = ZNCC
  int window = 5;                                  // odd; samples per patch side
  int dilation = 3;                                // pixels between samples: a 13×13 px span, 75 channels
  int stride = 1;                                  // feature pixels every `stride` image pixels
};

template <class V>
void VisitFields(V& v, FeatureOptions& o) {
  v("kind", o.kind);
  v("window", o.window);
  v("dilation", o.dilation);
  v("stride", o.stride);
}

class StereoMatcher {
 public:
  virtual ~StereoMatcher() = default;
  // `left` and `right` are a rectified pair of the same size (8-bit grey or BGR). Throws
  // confmap::Error if they are not. Fills `out`, reusing its buffers when the sizes match: a frame
  // loop that keeps one StereoMatch avoids re-faulting hundreds of MB of feature pages per frame.
  virtual void Match(const cv::Mat& left, const cv::Mat& right, StereoMatch& out) const = 0;
  StereoMatch Match(const cv::Mat& left, const cv::Mat& right) const {
    StereoMatch out;
    Match(left, right, out);
    return out;
  }
  virtual std::string Name() const = 0;
};

}  // namespace confmap
