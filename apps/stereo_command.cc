// `confmap stereo`: disparity, confidence and depth for one stereo pair, with pictures to look at.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/core/colormap.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/parallel.h"
#include "confmap/core/timer.h"
#include "confmap/core/atomic_file.h"
#include "confmap/core/npy.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/stereo_evaluation.h"
#include "confmap/stereo/calibration.h"
#include "confmap/stereo/pfm.h"
#include "confmap/stereo/stereo_rig.h"
#include "confmap/stereo/stereo.h"
#include "confmap/viz/map_render.h"

namespace confmap::cli {
namespace {

struct StereoArgs {
  std::string left, right, calib, out;
  double fx = 0, baseline = 0, cx = NAN, cy = NAN;
  StereoOptions options;
  Preset preset = kDefaultPreset;
  RectifyOptions rectify;
};

// The map's confidence scale (core/colormap.h) as an OpenCV BGR pixel.
cv::Vec3b VibgyorBgr(float t) {
  const Rgb rgb = Vibgyor(t, 0.0f, 1.0f);
  return {rgb[2], rgb[1], rgb[0]};
}

// False colour of a float image, `lo` violet and `hi` red (lo > hi reverses the scale); NaN black.
cv::Mat FalseColour(const cv::Mat& values, float lo, float hi) {
  std::array<cv::Vec3b, 256> lut;
  for (int i = 0; i < 256; ++i) lut[i] = VibgyorBgr(i / 255.0f);
  cv::Mat out(values.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  const float scale = hi != lo ? 255.0f / (hi - lo) : 0.0f;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const float v = values.at<float>(y, x);
      if (std::isfinite(v)) out.at<cv::Vec3b>(y, x) = lut[static_cast<int>(std::clamp((v - lo) * scale, 0.0f, 255.0f))];
    }
  return out;
}

// Fixed-point 16-bit PNG of value · scale; NaN (and negatives) as 0.
cv::Mat Fixed16(const cv::Mat& values, float scale) {
  cv::Mat out(values.size(), CV_16U);
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const float v = values.at<float>(y, x);
      out.at<uint16_t>(y, x) = std::isfinite(v) ? cv::saturate_cast<uint16_t>(v * scale) : 0;
    }
  return out;
}

// The 1st and 99th percentiles of the finite values, so a few outliers do not flatten the picture.
std::pair<float, float> FiniteRange(const cv::Mat& values) {
  std::vector<float> finite;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x)
      if (std::isfinite(values.at<float>(y, x))) finite.push_back(values.at<float>(y, x));
  if (finite.empty()) return {0.0f, 1.0f};
  auto at = [&](double q) {
    auto it = finite.begin() + static_cast<std::ptrdiff_t>(q * (finite.size() - 1));
    std::nth_element(finite.begin(), it, finite.end());
    return *it;
  };
  return {at(0.01), at(0.99)};
}

cv::Mat Labelled(const cv::Mat& image, const std::string& label) {
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = image.clone();
  const double scale = std::max(0.5, bgr.cols / 900.0);
  cv::putText(bgr, label, cv::Point(10, static_cast<int>(30 * scale)), cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), static_cast<int>(2 * scale) + 1);
  return bgr;
}

// The calibrated rig, or an already rectified one from --fx and --baseline.
StereoRig StereoRigOf(const StereoArgs& a, cv::Size size) {
  if (!a.calib.empty()) return StereoRig::From(LoadStereoCalibration(a.calib), size, a.rectify);
  if (!(a.fx > 0) || !(a.baseline > 0))
    Fail("stereo: give --calib FILE, or --fx and --baseline (positive) for an already rectified pair");
  const PinholeCamera camera{a.fx, a.fx, std::isnan(a.cx) ? (size.width - 1) / 2.0 : a.cx,
                             std::isnan(a.cy) ? (size.height - 1) / 2.0 : a.cy, size.width, size.height};
  return StereoRig::Rectified(camera, a.baseline);
}

// The pair as read, checked to be of one size and channel count.
std::pair<cv::Mat, cv::Mat> ReadPair(const StereoArgs& a) {
  cv::Mat left = ReadStereoImage(a.left), right = ReadStereoImage(a.right);
  if (left.size() != right.size())
    Fail("{}: the right image is {}x{} but the left image {} is {}x{}", a.right, right.cols, right.rows, a.left,
         left.cols, left.rows);
  if (left.channels() != right.channels())
    Fail("{}: the right image has {} channels but the left image {} has {}", a.right, right.channels(), a.left,
         left.channels());
  return {left, right};
}

// left | disparity over confidence | depth, each labelled.
cv::Mat Panel(const cv::Mat& left, const StereoFrame& frame) {
  const auto [dlo, dhi] = FiniteRange(frame.disparity);
  const auto [zlo, zhi] = FiniteRange(frame.depth);
  cv::Mat top, bottom, panel;
  cv::hconcat(Labelled(left, "left"), Labelled(FalseColour(frame.disparity, dlo, dhi), "disparity"), top);
  cv::hconcat(Labelled(FalseColour(frame.confidence, 0.0f, 1.0f), "confidence (violet low, red high)"),
              Labelled(FalseColour(frame.depth, zhi, zlo), fmt::format("depth {:.2f} m (red) - {:.2f} m (violet)", zlo, zhi)), bottom);
  cv::vconcat(top, bottom, panel);
  return panel;
}

// The images of the frame: disparity, confidence and depth as data and pictures, the network's
// outputs when asked for.
void WriteImages(const std::string& dir, const StereoArgs& a, const StereoDepth& stereo, const cv::Mat& left,
                 const StereoFrame& frame) {
  WritePfm(dir + "disparity.pfm", frame.disparity);
  WritePng(dir + "disparity.png", Fixed16(frame.disparity, 256.0f));
  WritePng(dir + "confidence.png", Fixed16(frame.confidence, 65535.0f));
  WritePng(dir + "confidence_color.png", FalseColour(frame.confidence, 0.0f, 1.0f));
  WritePfm(dir + "depth.pfm", frame.depth);
  if (!a.calib.empty()) WritePng(dir + "left_rectified.png", left);
  if (const auto* raft = dynamic_cast<const RaftMatcher*>(&stereo.matcher()); raft && a.options.raft.save_network_outputs) {
    WriteNpy(dir + "flow.npy", raft->last_outputs().flow);
    WriteNpy(dir + "fmap_left.npy", raft->last_outputs().fmap_left);
    WriteNpy(dir + "fmap_right.npy", raft->last_outputs().fmap_right);
  }
  WritePng(dir + "panel.png", Panel(left, frame));
}

void Run(StereoArgs& a) {
  StereoOptions& options = a.options;
  CheckPresetInputs(a.preset, options, "raft.weights");
  if (options.threads > 0) cv::setNumThreads(ResolveThreadCount(options.threads));
  auto [left, right] = ReadPair(a);
  const StereoRig rig = StereoRigOf(a, left.size());
  std::tie(left, right) = rig.Rectify(left, right);
  const PinholeCamera& camera = rig.camera();

  EnsureDirectory(a.out);
  StereoDepth stereo(options);
  const StereoFrame frame = stereo.Compute(left, right, camera.fx, rig.baseline());
  const std::string dir = a.out + "/";
  WriteImages(dir, a, stereo, left, frame);
  const std::vector<StereoPoint> points = BackProject(frame.depth, frame.confidence, camera);
  PointCloud cloud = ToPointCloud(points);
  for (const StereoPoint& p : points) cloud.colors.push_back(Vibgyor(std::isnan(p.confidence) ? 0.0f : p.confidence, 0.0f, 1.0f));
  WritePly(dir + "points.ply", cloud);

  WriteTextFileAtomically(dir + "config.yaml", PresetYamlLine(a.preset) + OptionsToYaml(options));
  const nlohmann::json summary = {
      {"width", left.cols},
      {"height", left.rows},
      {"fx", camera.fx},
      {"cx", camera.cx},
      {"cy", camera.cy},
      {"baseline", rig.baseline()},
      {"disparity_pixels", cv::countNonZero(frame.disparity == frame.disparity)},
      {"depth_pixels", cv::countNonZero(frame.depth == frame.depth)},
      {"points", points.size()},
      {"matcher_ms", frame.matcher_ms},
      {"features_ms", frame.features_ms},
      {"confidence_ms", frame.confidence_ms},
      {"depth_ms", frame.depth_ms},
  };
  WriteTextFileAtomically(dir + "stereo.json", JsonFileText(summary));
  spdlog::info("stereo: {} points, matcher {:.0f} ms, confidence {:.0f} ms, depth {:.0f} ms -> {}", points.size(),
               frame.matcher_ms, frame.confidence_ms, frame.depth_ms, a.out);
}

std::function<void()> Setup(CLI::App& app) {
  auto a = std::make_shared<StereoArgs>();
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
  return [a] { Run(*a); };
}

}  // namespace
}  // namespace confmap::cli

CONFMAP_REGISTER_COMMAND(stereo, "stereo", "Disparity, confidence and depth for one stereo pair", confmap::cli::Setup);
