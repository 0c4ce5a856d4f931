#include "confmap/stereo/sgbm_matcher.h"

#include <cstdlib>
#include <limits>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/timer.h"
#include "confmap/stereo/census_sgm.h"
#include "confmap/stereo/features.h"

namespace confmap {

const std::vector<std::pair<SgbmMode, std::string>>& EnumNames<SgbmMode>::Get() {
  static const std::vector<std::pair<SgbmMode, std::string>> names = {
      {SgbmMode::kSgbm, "sgbm"}, {SgbmMode::kHh, "hh"}, {SgbmMode::kThreeWay, "3way"}, {SgbmMode::kHh4, "hh4"},
      {SgbmMode::kCensus, "census"}};
  return names;
}

const std::vector<std::pair<FeatureKind, std::string>>& EnumNames<FeatureKind>::Get() {
  static const std::vector<std::pair<FeatureKind, std::string>> names = {
      {FeatureKind::kZeroMeanPatch, "zero_mean_patch"}, {FeatureKind::kPatchGradient, "patch_gradient"}};
  return names;
}

namespace {

void ValidateSgbm(const SgbmOptions& o) {
  // Upper bounds keep one frame's work bounded (SGBM's cost volume is width × height × disparities).
  if (o.num_disparities < 16 || o.num_disparities % 16 != 0 || o.num_disparities > 1024)
    Fail("sgbm.num_disparities: expected a multiple of 16 in [16, 1024], got {}", o.num_disparities);
  if (o.block_size < 1 || o.block_size % 2 == 0 || o.block_size > 51)
    Fail("sgbm.block_size: expected an odd number in [1, 51], got {}", o.block_size);
  if (o.p1 < 0 || o.p2 < 0 || (o.p1 > 0 && o.p2 > 0 && o.p2 <= o.p1))
    Fail("sgbm.p2: expected p2 > p1 ≥ 0, got p1 = {}, p2 = {}", o.p1, o.p2);
  if (o.uniqueness < -1 || o.uniqueness > 100)
    Fail("sgbm.uniqueness: expected 0..100 percent or -1 (the mode's default), got {}", o.uniqueness);
  if (!(o.census_smoothing >= 0 && o.census_smoothing <= 5))
    Fail("sgbm.census_smoothing: expected 0 (none) to 5 pixels, got {}", o.census_smoothing);
}

// OpenCV's constant for each of its SGBM variants; the census mode is confmap's own (census_sgm.h)
// and never reaches OpenCV.
int OpenCvMode(SgbmMode mode) {
  static const std::map<SgbmMode, int> modes = {{SgbmMode::kSgbm, cv::StereoSGBM::MODE_SGBM},
                                                {SgbmMode::kHh, cv::StereoSGBM::MODE_HH},
                                                {SgbmMode::kThreeWay, cv::StereoSGBM::MODE_SGBM_3WAY},
                                                {SgbmMode::kHh4, cv::StereoSGBM::MODE_HH4}};
  return modes.at(mode);
}

// Left-view disparity of (left, right) as float pixels, NaN where OpenCV found none.
cv::Mat RunSgbm(const cv::Mat& left, const cv::Mat& right, const SgbmOptions& o) {
  const int channels = left.channels(), area = o.block_size * o.block_size;
  const int p1 = o.p1 > 0 ? o.p1 : 8 * channels * area;
  const int p2 = o.p2 > 0 ? o.p2 : 32 * channels * area;
  const int uniqueness = o.uniqueness >= 0 ? o.uniqueness : 10;
  auto sgbm = cv::StereoSGBM::create(0, o.num_disparities, o.block_size, p1, p2, o.disp12_max_diff, 0, uniqueness,
                                     o.speckle_window, o.speckle_range, OpenCvMode(o.mode));
  cv::Mat l = left, r = right;
  const int pad = o.pad_left ? o.num_disparities : 0;
  if (pad > 0) {
    // Replicated edge columns give the leftmost pixels something to match; the search then lets
    // pixels whose true match lies inside the image find it (OpenCV skips columns x < numDisparities).
    cv::copyMakeBorder(left, l, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, r, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  }
  // Disparities in 1/16 px, negative where none, aggregated from the top down; with
  // `bidirectional`, also from the bottom up (the matcher run on the upside-down pair).
  auto match = [&](bool flipped) {
    cv::Mat fixed;
    if (flipped) {
      cv::Mat l_flipped, r_flipped;
      cv::flip(l, l_flipped, 0);
      cv::flip(r, r_flipped, 0);
      sgbm->compute(l_flipped, r_flipped, fixed);
      cv::flip(fixed, fixed, 0);
    } else {
      sgbm->compute(l, r, fixed);
    }
    return fixed(cv::Rect(pad, 0, left.cols, left.rows));
  };
  const bool one_sided = o.mode == SgbmMode::kSgbm || o.mode == SgbmMode::kThreeWay;  // hh, hh4 are symmetric
  const cv::Mat down = match(false), up = o.bidirectional && one_sided ? match(true) : cv::Mat();
  cv::Mat out(left.size(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  constexpr int kOne = cv::StereoMatcher::DISP_SCALE;
  for (int y = 0; y < out.rows; ++y) {
    const int16_t *d = down.ptr<int16_t>(y), *u = up.empty() ? nullptr : up.ptr<int16_t>(y);
    float* o_row = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      // Where the two runs agree within a pixel their lags cancel; elsewhere the top-down match
      // stands as it is, so the density does not change.
      const bool both = u != nullptr && d[x] >= 0 && u[x] >= 0 && std::abs(d[x] - u[x]) <= kOne;
      o_row[x] = d[x] < 0 ? nan : both ? (d[x] + u[x]) * (0.5f / kOne) : d[x] * (1.0f / kOne);
    }
  }
  return out;
}

// OpenCV's fixed-point disparities (1/16 px, negative for none) as float pixels with NaN.
cv::Mat FixedToFloat(const cv::Mat& fixed) {
  cv::Mat out(fixed.size(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < out.rows; ++y) {
    const int16_t* d = fixed.ptr<int16_t>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) o[x] = d[x] < 0 ? nan : d[x] * (1.0f / CensusSgm::kDispScale);
  }
  return out;
}

CensusSgmParams CensusParams(const SgbmOptions& o) {
  CensusSgmParams params;
  params.num_disparities = o.num_disparities;
  if (o.p1 > 0) params.p1 = o.p1;
  if (o.p2 > 0) params.p2 = o.p2;
  if (o.uniqueness >= 0) params.uniqueness = o.uniqueness;
  return params;
}

void ValidatePair(const cv::Mat& left, const cv::Mat& right) {
  if (left.empty() || right.empty()) Fail("stereo: empty {} image", left.empty() ? "left" : "right");
  if (left.size() != right.size())
    Fail("stereo: left image is {}x{} but right image is {}x{}", left.cols, left.rows, right.cols, right.rows);
  if (left.type() != right.type()) Fail("stereo: left and right images differ in type (channels or bit depth)");
  if (left.depth() != CV_8U || (left.channels() != 1 && left.channels() != 3))
    Fail("stereo: expected 8-bit grey or BGR images, got {} channels of depth {}", left.channels(), left.depth());
}

}  // namespace

SgbmMatcher::SgbmMatcher(const SgbmOptions& sgbm, const FeatureOptions& features, bool compute_right, int threads,
                         bool compute_features)
    : sgbm_(sgbm), features_(features), compute_right_(compute_right), threads_(threads),
      compute_features_(compute_features) {
  ValidateSgbm(sgbm_);
  ValidateFeatureOptions(features_);
  if (sgbm_.mode == SgbmMode::kCensus) census_ = std::make_unique<CensusSgm>(CensusParams(sgbm_));
}

SgbmMatcher::~SgbmMatcher() = default;

void SgbmMatcher::RunCensus(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                            cv::Mat* disparity_right) const {
  cv::Mat l = left, r = right;
  if (left.channels() == 3) {
    cv::cvtColor(left, l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, r, cv::COLOR_BGR2GRAY);
  }
  if (sgbm_.census_smoothing > 0) {
    // A light blur before the census words: in low contrast and backscatter the grey-level noise
    // flips the comparisons of flat regions, and the words then match anywhere (docs/benchmarks.md,
    // "Presets").
    cv::Mat ls, rs;
    cv::GaussianBlur(l, ls, cv::Size(0, 0), sgbm_.census_smoothing);
    cv::GaussianBlur(r, rs, cv::Size(0, 0), sgbm_.census_smoothing);
    l = ls;
    r = rs;
  }
  cv::Mat fixed_left, fixed_right;
  census_->Match(l, r, threads_, fixed_left, disparity_right != nullptr ? &fixed_right : nullptr);
  // Each view: a 3×3 median, as SGM implementations apply, takes single-pixel outliers out (a pixel
  // keeps its own value where it or the median is unmatched), then the speckle filter, then float
  // pixels. docs/benchmarks.md has the census mode's design choices measured.
  const auto finish = [&](cv::Mat& fixed) {
    cv::Mat filtered;
    cv::medianBlur(fixed, filtered, 3);
    for (int y = 0; y < fixed.rows; ++y) {
      int16_t* d = fixed.ptr<int16_t>(y);
      const int16_t* m = filtered.ptr<int16_t>(y);
      for (int x = 0; x < fixed.cols; ++x) d[x] = d[x] >= 0 && m[x] >= 0 ? m[x] : d[x];
    }
    if (sgbm_.speckle_window > 0)
      cv::filterSpeckles(fixed, -CensusSgm::kDispScale, sgbm_.speckle_window,
                         sgbm_.speckle_range * CensusSgm::kDispScale);
    return FixedToFloat(fixed);
  };
  disparity = finish(fixed_left);
  if (disparity_right != nullptr) *disparity_right = finish(fixed_right);
}

cv::Mat SgbmMatcher::MatchDisparity(const cv::Mat& left, const cv::Mat& right) const {
  ValidatePair(left, right);
  if (census_ != nullptr) {
    cv::Mat disparity;
    RunCensus(left, right, disparity, nullptr);
    return disparity;
  }
  return RunSgbm(left, right, sgbm_);
}

void SgbmMatcher::Match(const cv::Mat& left, const cv::Mat& right, StereoMatch& match) const {
  ValidatePair(left, right);
  Timer timer;
  if (census_ != nullptr) {
    // Both views come from the one aggregated volume.
    RunCensus(left, right, match.disparity, compute_right_ ? &match.disparity_right : nullptr);
    if (!compute_right_) match.disparity_right.release();
  } else {
    match.disparity = RunSgbm(left, right, sgbm_);
    if (compute_right_) {
      // The right view's disparity is the left-view disparity of the mirrored, swapped pair.
      cv::Mat left_flipped, right_flipped;
      cv::flip(right, left_flipped, 1);
      cv::flip(left, right_flipped, 1);
      cv::flip(RunSgbm(left_flipped, right_flipped, sgbm_), match.disparity_right, 1);
    } else {
      match.disparity_right.release();
    }
  }
  Timer feature_timer;
  if (compute_features_ && features_.stride == 1) {
    // Rows on demand: the confidence builds them in cache (see FeatureMap).
    PrepareFeatureRows(left, features_, match.left_features);
    PrepareFeatureRows(right, features_, match.right_features);
  } else if (compute_features_) {
    ComputeFeatures(left, features_, threads_, match.left_features);
    ComputeFeatures(right, features_, threads_, match.right_features);
  } else {
    match.left_features = match.right_features = FeatureMap();
  }
  match.features_ms = feature_timer.Seconds() * 1e3;
  match.matcher_ms = timer.Seconds() * 1e3;
}

}  // namespace confmap
