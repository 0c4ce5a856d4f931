// `confmap eval-stereo`: disparity accuracy and confidence quality of the stereo stage against a
// ground-truth disparity image, printed as one JSON object.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "apps/stereo_eval_options.h"
#include "confmap/core/options.h"
#include "confmap/jobs/stereo_evaluation.h"

namespace confmap::cli {
namespace {

struct EvalArgs {
  StereoPairFiles pair;
  StereoEvalOptions stereo;
};

void Run(EvalArgs& a) {
  const StereoOptions& options = a.stereo.Resolve();
  const StereoPairScores scores = EvaluateStereoPair(a.pair, options, a.stereo.num_disparities);
  nlohmann::json out = StereoScoresJson(scores);
  out["preset"] = EnumToString(a.stereo.preset);
  out["confidence"] = EnumToString(options.confidence.mode);
  out["features"] = EnumToString(options.features.kind);
  std::printf("%s\n", out.dump().c_str());
}

std::function<void()> Setup(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  app.add_option("--left", a->pair.left, "Rectified left image")->required();
  app.add_option("--right", a->pair.right, "Rectified right image")->required();
  app.add_option("--gt", a->pair.gt, "Ground-truth disparity of the left image (PNG, PGM or PFM; 0 = unknown)")
      ->required();
  app.add_option("--gt-scale", a->pair.gt_scale, "Ground-truth value per pixel of disparity")->capture_default_str();
  AddStereoEvalOptions(app, a->stereo);
  return [a] { Run(*a); };
}

}  // namespace
}  // namespace confmap::cli

CONFMAP_REGISTER_COMMAND(eval_stereo, "eval-stereo", "Score stereo disparity and confidence against ground truth",
                         confmap::cli::Setup);
