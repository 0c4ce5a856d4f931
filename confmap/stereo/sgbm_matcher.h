// The classical matcher: OpenCV's semi-global block matching, or confmap's own census SGM
// (census_sgm.h), with handcrafted features for the confidence. Owns: padding the pair on the left
// so every column is searched, converting fixed-point output to float pixels with NaN for invalid,
// the right-view disparity (by matching the mirrored pair, or from the census volume) when a
// confidence mode needs it, the census mode's median and speckle filtering. Does not own: the
// confidence formula or depth.
#pragma once

#include <memory>

#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

class CensusSgm;

class SgbmMatcher : public StereoMatcher {
 public:
  // compute_right: also match the mirrored pair to return disparity_right (doubles the time).
  // compute_features: hand over feature maps; a confidence without the cosine does not need them.
  // At stride 1 they are rows computed on demand (FeatureMap::rows), otherwise materialised.
  // OpenCV's own threads are whatever cv::setNumThreads last set; `threads` drives the rest.
  SgbmMatcher(const SgbmOptions& sgbm, const FeatureOptions& features, bool compute_right, int threads,
              bool compute_features = true);
  ~SgbmMatcher() override;

  using StereoMatcher::Match;
  void Match(const cv::Mat& left, const cv::Mat& right, StereoMatch& out) const override;
  std::string Name() const override { return "sgbm"; }

  // Disparity of the left image only (CV_32F, NaN invalid), without features.
  cv::Mat MatchDisparity(const cv::Mat& left, const cv::Mat& right) const;

 private:
  // mode census: both views' disparities, speckle-filtered, as float pixels with NaN.
  void RunCensus(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity, cv::Mat* disparity_right) const;

  SgbmOptions sgbm_;
  std::unique_ptr<CensusSgm> census_;  // mode census only
  FeatureOptions features_;
  bool compute_right_;
  int threads_;
  bool compute_features_;
};

}  // namespace confmap
