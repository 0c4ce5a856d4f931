// `confmap eval-stereo`: disparity accuracy and confidence quality of the stereo stage against a
// ground-truth disparity image, printed as one JSON object.
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "apps/command.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/timer.h"
#include "confmap/eval/stereo_metrics.h"
#include "confmap/stereo/stereo.h"

namespace confmap::cli {
namespace {

struct EvalArgs {
  std::string left, right, gt;
  double gt_scale = 1.0;
  std::string matcher, confidence, features, sgbm_mode;
  int num_disparities = 0;  // 0: the ground truth's largest disparity, rounded up to a multiple of 16
  StereoOptions options;
};

cv::Mat ReadImage(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) Fail("{}: cannot read the image (no such file)", path);
  cv::Mat image = cv::imread(path, cv::IMREAD_ANYCOLOR);
  if (image.empty()) Fail("{}: cannot read the image", path);
  return image;
}

void Run(EvalArgs& a) {
  StereoOptions& options = a.options;
  options.matcher = EnumFromString<MatcherKind>(a.matcher, "--matcher");
  options.confidence.mode = EnumFromString<ConfidenceMode>(a.confidence, "--confidence");
  options.features.kind = EnumFromString<FeatureKind>(a.features, "--features");
  options.sgbm.mode = EnumFromString<SgbmMode>(a.sgbm_mode, "--sgbm-mode");
  if (options.threads > 0) cv::setNumThreads(options.threads);
  const cv::Mat left = ReadImage(a.left), right = ReadImage(a.right);
  if (left.size() != right.size())
    Fail("{}: the right image is {}x{} but the left image {} is {}x{}", a.right, right.cols, right.rows, a.left,
         left.cols, left.rows);
  const cv::Mat gt = ReadGroundTruthDisparity(a.gt, a.gt_scale);
  if (gt.size() != left.size())
    Fail("{}: the ground truth is {}x{} but the images are {}x{}", a.gt, gt.cols, gt.rows, left.cols, left.rows);
  if (a.num_disparities > 0) {
    options.sgbm.num_disparities = a.num_disparities;
  } else {
    double max_gt = 0;
    cv::Mat finite = gt.clone();
    cv::patchNaNs(finite, 0);
    cv::minMaxLoc(finite, nullptr, &max_gt);
    options.sgbm.num_disparities = std::max(16, (static_cast<int>(std::floor(max_gt)) + 1 + 15) / 16 * 16);
  }

  const auto matcher = MakeStereoMatcher(options);
  const StereoMatch match = matcher->Match(left, right);
  Timer timer;
  const cv::Mat confidence = ComputeConfidence(match, options.confidence, options.threads);
  const double confidence_ms = timer.Seconds() * 1e3;
  const StereoMetrics m = EvaluateDisparity(match.disparity, confidence, gt);
  const nlohmann::json out = {
      {"epe", m.epe},
      {"bad2", m.bad2},
      {"bad3", m.bad3},
      {"bad4", m.bad4},
      {"bad2_est", m.bad2_est},
      {"bad3_est", m.bad3_est},
      {"density", m.density},
      {"auc", m.auc},
      {"auc_optimal", m.auc_optimal},
      {"auc_random", m.auc_random},
      {"auc_bad3", m.auc_bad3},
      {"auc_bad3_optimal", m.auc_bad3_optimal},
      {"auc_bad3_random", m.auc_bad3_random},
      {"matcher_ms", match.matcher_ms},
      {"confidence_ms", confidence_ms},
      {"features_ms", match.features_ms},
      {"num_disparities", options.sgbm.num_disparities},
      {"matcher", matcher->Name()},
      {"confidence", EnumToString(options.confidence.mode)},
      {"features", EnumToString(options.features.kind)},
  };
  std::printf("%s\n", out.dump().c_str());
}

std::function<void()> Setup(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  AddConfigOption(app, a->options);
  StereoOptions& o = a->options;
  a->matcher = EnumToString(o.matcher);
  a->confidence = EnumToString(o.confidence.mode);
  a->features = EnumToString(o.features.kind);
  a->sgbm_mode = EnumToString(o.sgbm.mode);
  app.add_option("--left", a->left, "Rectified left image")->required();
  app.add_option("--right", a->right, "Rectified right image")->required();
  app.add_option("--gt", a->gt, "Ground-truth disparity of the left image (PNG or PFM; 0 = unknown)")->required();
  app.add_option("--gt-scale", a->gt_scale, "Ground-truth value per pixel of disparity")->capture_default_str();
  app.add_option("--matcher", a->matcher, "Matcher: " + EnumChoices<MatcherKind>())->capture_default_str();
  app.add_option("--confidence", a->confidence, "Confidence: " + EnumChoices<ConfidenceMode>())->capture_default_str();
  app.add_option("--features", a->features, "Features for the confidence: " + EnumChoices<FeatureKind>())
      ->capture_default_str();
  app.add_option("--window", o.features.window, "Feature patch samples per side (odd)")->capture_default_str();
  app.add_option("--dilation", o.features.dilation, "Pixels between feature patch samples")->capture_default_str();
  app.add_option("--stride", o.features.stride, "Feature map stride in pixels")->capture_default_str();
  app.add_option("--num-disparities", a->num_disparities,
                 "Disparity search range (multiple of 16; default: the ground truth's maximum, rounded up)");
  app.add_option("--sgbm-mode", a->sgbm_mode, "OpenCV SGBM variant: " + EnumChoices<SgbmMode>())->capture_default_str();
  app.add_option("--pad-left", o.sgbm.pad_left, "Pad the pair on the left so every column is matched (true|false)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str();
  return [a] { Run(*a); };
}

}  // namespace
}  // namespace confmap::cli

CONFMAP_REGISTER_COMMAND(eval_stereo, "eval-stereo", "Score stereo disparity and confidence against ground truth",
                         confmap::cli::Setup);
