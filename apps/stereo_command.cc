// `confmap stereo`: disparity, confidence and depth for one stereo pair, with pictures to look at
// (the job: jobs/stereo_pair.h).
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/jobs/stereo_pair.h"

namespace confmap::cli {
namespace {

std::function<void()> Setup(CLI::App& app) {
  auto a = std::make_shared<StereoPairOptions>();
  a->preset = AddPresetAndConfigOptions(app, a->options, a->options);
  StereoOptions& o = a->options;
  app.add_option("--left", a->left, "Left image")->required();
  app.add_option("--right", a->right, "Right image")->required();
  auto* calib = app.add_option("--calib", a->calib, "Kalibr camchain YAML or OpenCV stereo YAML/XML (raw pair)");
  auto* fx = app.add_option("--fx", a->fx, "Focal length in pixels of an already rectified pair")->excludes(calib);
  app.add_option("--baseline", a->baseline, "Baseline in metres of an already rectified pair")->excludes(calib)->needs(fx);
  fx->needs(app.get_option("--baseline"));
  app.add_option("--cx", a->cx, "Principal point x (default: image centre)")->needs(fx);
  app.add_option("--cy", a->cy, "Principal point y (default: image centre)")->needs(fx);
  app.add_option("--out", a->out, "Output folder")->required();
  AddEnumOption(app, "--matcher", o.matcher, "Matcher");
  AddEnumOption(app, "--sgbm-mode", o.sgbm.mode,
                "Classical matcher: an OpenCV SGBM variant, or census (confmap's own SGM, both views in one pass)");
  AddEnumOption(app, "--confidence", o.confidence.mode, "Confidence");
  AddEnumOption(app, "--features", o.features.kind, "Features for the confidence");
  app.add_option("--window", o.features.window, "Feature patch samples per side (odd)")->capture_default_str();
  app.add_option("--dilation", o.features.dilation, "Pixels between feature patch samples")->capture_default_str();
  app.add_option("--min-confidence", o.depth.min_confidence, "C_min: depth is dropped below it")->capture_default_str();
  app.add_option("--num-disparities", o.sgbm.num_disparities, "Disparity search range (multiple of 16)")
      ->capture_default_str();
  app.add_option_function<std::string>(
      "--weights",
      [&o](const std::string& path) {
        o.raft.weights = path;
        o.matcher = MatcherKind::kRaft;
      },
      "RAFT-Stereo checkpoint in the official format; selects --matcher raft");
  AddEnumOption(app, "--raft-config", o.raft.config, "RAFT-Stereo preset; auto reads it from the checkpoint");
  app.add_option("--iters", o.raft.iters, "RAFT-Stereo GRU iterations (0 = the preset's)")->capture_default_str();
  AddEnumOption(app, "--raft-precision", o.raft.precision,
                "RAFT-Stereo convolutions: float32, or bfloat16 (faster where the CPU has AVX512-BF16)");
  app.add_flag("--save-network-outputs", o.raft.save_network_outputs,
               "Also write the raw RAFT-Stereo outputs as NumPy files: flow.npy, fmap_left.npy, fmap_right.npy");
  app.add_option("--z-min", o.depth.z_min, "Nearest depth kept, metres")->capture_default_str();
  app.add_option("--z-max", o.depth.z_max, "Farthest depth kept, metres")->capture_default_str();
  app.add_option("--alpha", a->rectify.alpha, "Rectification: 0 crops to valid pixels, 1 keeps all")->capture_default_str();
  app.add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str();
  return [a] {
    const nlohmann::json s = RunStereoPair(*a);
    spdlog::info("stereo: {} points, matcher {:.0f} ms, confidence {:.0f} ms, depth {:.0f} ms -> {}",
                 s["points"].get<std::size_t>(), s["matcher_ms"].get<double>(), s["confidence_ms"].get<double>(),
                 s["depth_ms"].get<double>(), a->out);
  };
}

}  // namespace
}  // namespace confmap::cli

CONFMAP_REGISTER_COMMAND(stereo, "stereo", "Disparity, confidence and depth for one stereo pair", confmap::cli::Setup);
