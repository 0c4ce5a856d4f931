#include "confmap/stereo/stereo.h"

#include <cmath>

#include "confmap/core/error.h"
#include "confmap/core/timer.h"
#include "confmap/stereo/sgbm_matcher.h"

namespace confmap {

const std::vector<std::pair<MatcherKind, std::string>>& EnumNames<MatcherKind>::Get() {
  static const std::vector<std::pair<MatcherKind, std::string>> names = {{MatcherKind::kSgbm, "sgbm"},
                                                                         {MatcherKind::kRaft, "raft"}};
  return names;
}

std::unique_ptr<StereoMatcher> MakeStereoMatcher(const StereoOptions& options) {
  switch (options.matcher) {
    case MatcherKind::kSgbm:
      return std::make_unique<SgbmMatcher>(options.sgbm, options.features,
                                           NeedsRightDisparity(options.confidence.mode), options.threads,
                                           NeedsFeatures(options.confidence));
    case MatcherKind::kRaft:
      return MakeRaftMatcher(options.raft, NeedsRightDisparity(options.confidence.mode), options.threads);
  }
  throw Error("internal: unknown matcher");
}

namespace {

// The threads are checked before the matcher is made from them.
const StereoOptions& CheckedThreads(const StereoOptions& options) {
  if (options.threads < 0) Fail("stereo.threads: expected 0 (all cores) or more, got {}", options.threads);
  return options;
}

}  // namespace

StereoDepth::StereoDepth(const StereoOptions& options)
    : options_(CheckedThreads(options)), matcher_(MakeStereoMatcher(options)) {
  // Checked here, before a run's first frame, rather than by the depth stage at it.
  const DepthOptions& d = options.depth;
  if (!(d.z_min >= 0 && d.z_max > d.z_min && std::isfinite(d.z_max)))
    Fail("stereo.depth: expected 0 ≤ z_min < z_max (--z-max), got z_min = {}, z_max = {}", d.z_min, d.z_max);
  if (std::isnan(d.min_confidence)) Fail("stereo.depth.min_confidence: must be a number (--min-confidence), got nan");
}

StereoFrame StereoDepth::Compute(const cv::Mat& left, const cv::Mat& right, double focal, double baseline) {
  StereoFrame frame;
  StereoMatch& match = match_;
  matcher_->Match(left, right, match);
  frame.matcher_ms = match.matcher_ms;
  frame.features_ms = match.features_ms;
  Timer timer;
  frame.confidence = ComputeConfidence(match, options_.confidence, options_.threads);
  frame.confidence_ms = timer.Seconds() * 1e3;
  timer.Reset();
  frame.depth = DisparityToDepth(match.disparity, frame.confidence, focal, baseline, options_.depth);
  frame.depth_ms = timer.Seconds() * 1e3;
  frame.disparity = match.disparity;
  return frame;
}

}  // namespace confmap
