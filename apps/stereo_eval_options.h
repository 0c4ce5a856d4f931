// The matcher, feature and confidence options that `eval-stereo` and `eval-stereo-suite` share:
// one declaration, so both commands take the same flags with the same defaults and help.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/core/utility.hpp>

#include "apps/command.h"
#include "confmap/core/options.h"
#include "confmap/core/parallel.h"
#include "confmap/stereo/stereo.h"

namespace confmap::cli {

struct StereoEvalOptions {
  std::string matcher, confidence, features, sgbm_mode;  // enum names, resolved by Resolve()
  int num_disparities = 0;  // 0: the ground truth's largest disparity, rounded up to a multiple of 16
  StereoOptions options;
  Preset preset = kDefaultPreset;

  // The enum names into `options`; sets OpenCV's thread count. Throws naming the bad flag.
  const StereoOptions& Resolve() {
    options.matcher = EnumFromString<MatcherKind>(matcher, "--matcher");
    options.confidence.mode = EnumFromString<ConfidenceMode>(confidence, "--confidence");
    options.features.kind = EnumFromString<FeatureKind>(features, "--features");
    options.sgbm.mode = EnumFromString<SgbmMode>(sgbm_mode, "--sgbm-mode");
    if (options.threads > 0) cv::setNumThreads(ResolveThreadCount(options.threads));
    CheckPresetInputs(preset, options, "raft.weights");
    return options;
  }
};

// --config and the matcher/feature/confidence flags, bound to `a` (which must outlive the app).
inline void AddStereoEvalOptions(CLI::App& app, StereoEvalOptions& a) {
  a.preset = AddPresetAndConfigOptions(app, a.options, a.options);
  StereoOptions& o = a.options;
  a.matcher = EnumToString(o.matcher);
  a.confidence = EnumToString(o.confidence.mode);
  a.features = EnumToString(o.features.kind);
  a.sgbm_mode = EnumToString(o.sgbm.mode);
  app.add_option("--matcher", a.matcher, "Matcher: " + EnumChoices<MatcherKind>())->capture_default_str();
  app.add_option("--confidence", a.confidence, "Confidence: " + EnumChoices<ConfidenceMode>())->capture_default_str();
  app.add_option("--features", a.features, "Features for the confidence: " + EnumChoices<FeatureKind>())
      ->capture_default_str();
  app.add_option("--window", o.features.window, "Feature patch samples per side (odd)")->capture_default_str();
  app.add_option("--dilation", o.features.dilation, "Pixels between feature patch samples")->capture_default_str();
  app.add_option("--stride", o.features.stride, "Feature map stride in pixels")->capture_default_str();
  app.add_option("--num-disparities", a.num_disparities,
                 "Disparity search range (multiple of 16; default: each ground truth's maximum, rounded up)");
  app.add_option("--sgbm-mode", a.sgbm_mode, "Classical matcher: an OpenCV SGBM variant, or census (confmap's own SGM): " + EnumChoices<SgbmMode>())->capture_default_str();
  app.add_option("--pad-left", o.sgbm.pad_left, "Pad the pair on the left so every column is matched (true|false)")
      ->capture_default_str();
  app.add_option("--bidirectional", o.sgbm.bidirectional,
                 "Also match the upside-down pair and average where both agree within a pixel (true|false)")
      ->capture_default_str();
  app.add_option_function<std::string>(
      "--weights",
      [&a](const std::string& path) {
        a.options.raft.weights = path;
        a.matcher = EnumToString(MatcherKind::kRaft);
      },
      "RAFT-Stereo checkpoint in the official format; selects --matcher raft");
  app.add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str();
}

}  // namespace confmap::cli
