// The stereo stage as one call: rectified pair in, disparity, confidence and depth out. Owns: the
// stage's options (matcher, features, confidence, depth) and building the matcher they describe.
// Does not own: rectification (rectifier.h; callers rectify first) or anything downstream.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/options.h"
#include "confmap/stereo/confidence.h"
#include "confmap/stereo/depth.h"
#include "confmap/stereo/raft/raft_matcher.h"
#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

enum class MatcherKind { kSgbm, kRaft };

template <>
struct EnumNames<MatcherKind> {
  static const std::vector<std::pair<MatcherKind, std::string>>& Get();
};

struct StereoOptions {
  MatcherKind matcher = MatcherKind::kSgbm;
  SgbmOptions sgbm;
  RaftOptions raft;  // matcher raft: checkpoint and architecture; features come from the network
  FeatureOptions features;
  ConfidenceOptions confidence;
  DepthOptions depth;
  int threads = 0;  // for feature and confidence loops; 0 = all cores
};

template <class V>
void VisitFields(V& v, StereoOptions& o) {
  v("matcher", o.matcher);
  v("sgbm", o.sgbm);
  v("raft", o.raft);
  v("features", o.features);
  v("confidence", o.confidence);
  v("depth", o.depth);
  v("threads", o.threads);
}

std::unique_ptr<StereoMatcher> MakeStereoMatcher(const StereoOptions& options);

struct StereoFrame {
  cv::Mat disparity;   // CV_32F pixels, NaN invalid
  cv::Mat confidence;  // CV_32F in [0, 1], NaN where there is none
  cv::Mat depth;       // CV_32F metres, NaN where dropped
  double matcher_ms = 0, features_ms = 0, confidence_ms = 0, depth_ms = 0;
};

// Runs matcher, confidence and depth on a rectified pair with focal length f (pixels) and baseline
// B (metres). Keeps the matcher's buffers from one frame to the next (not thread-safe).
class StereoDepth {
 public:
  explicit StereoDepth(const StereoOptions& options);
  StereoFrame Compute(const cv::Mat& left, const cv::Mat& right, double focal, double baseline);
  const StereoMatcher& matcher() const { return *matcher_; }
  const StereoMatch& last_match() const { return match_; }  // features etc. of the last frame

 private:
  StereoOptions options_;
  std::unique_ptr<StereoMatcher> matcher_;
  StereoMatch match_;
};

}  // namespace confmap
