// Stereo stage timings at 720×540 with 128 disparities: the matcher (SGBM on one or both views,
// plus its feature maps) against the confidence and depth that follow it. Prints one JSON object.
//   stereo_bench [--threads N] [--repeats R] [--left L --right R] [--sgbm-mode 3way|census|...]
// Default input: the Middlebury Aloe pair from opencv-doc, resized to 720×540 (disparities ≤ 119).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/timer.h"
#include "confmap/stereo/sgbm_matcher.h"
#include "confmap/stereo/stereo.h"

#ifndef CONFMAP_OPENCV_SAMPLES_DIR
#define CONFMAP_OPENCV_SAMPLES_DIR "/usr/share/doc/opencv-doc/examples/data"
#endif

using namespace confmap;

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, repeats = 5;
  SgbmMode sgbm_mode = SgbmOptions().mode;
  std::string left_path = std::string(CONFMAP_OPENCV_SAMPLES_DIR) + "/aloeL.jpg";
  std::string right_path = std::string(CONFMAP_OPENCV_SAMPLES_DIR) + "/aloeR.jpg";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--left")) left_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--right")) right_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--sgbm-mode")) sgbm_mode = EnumFromString<SgbmMode>(argv[i + 1], "--sgbm-mode");
  }
  cv::Mat left = cv::imread(left_path), right = cv::imread(right_path);
  if (left.empty() || right.empty()) {
    std::fprintf(stderr, "stereo_bench: cannot read %s / %s\n", left_path.c_str(), right_path.c_str());
    return 1;
  }
  const cv::Size size(720, 540);
  cv::resize(left, left, size, 0, 0, cv::INTER_AREA);
  cv::resize(right, right, size, 0, 0, cv::INTER_AREA);
  cv::setNumThreads(threads);

  nlohmann::json out = {{"width", size.width}, {"height", size.height}, {"num_disparities", 128},
                        {"threads", threads}, {"repeats", repeats},
                        {"sgbm_mode", EnumToString(sgbm_mode)}};
  for (ConfidenceMode mode : {ConfidenceMode::kCosine, ConfidenceMode::kCosineTimesLr, ConfidenceMode::kAgreement,
                              ConfidenceMode::kCombined}) {
    StereoOptions options;
    options.sgbm.num_disparities = 128;
    options.sgbm.mode = sgbm_mode;
    options.threads = threads;
    options.confidence.mode = mode;
    const SgbmMatcher matcher(options.sgbm, options.features, NeedsRightDisparity(mode), threads,
                              NeedsFeatures(options.confidence));
    std::vector<double> matcher_ms, features_ms, confidence_ms, depth_ms;
    StereoMatch match;  // reused across frames, as a frame loop would
    for (int r = 0; r < repeats + 1; ++r) {
      matcher.Match(left, right, match);
      Timer timer;
      const cv::Mat confidence = ComputeConfidence(match, options.confidence, threads);
      const double c_ms = timer.Seconds() * 1e3;
      timer.Reset();
      const cv::Mat depth = DisparityToDepth(match.disparity, confidence, 500.0, 0.1, options.depth);
      const double d_ms = timer.Seconds() * 1e3;
      if (r == 0) continue;  // warm-up
      matcher_ms.push_back(match.matcher_ms);
      features_ms.push_back(match.features_ms);
      confidence_ms.push_back(c_ms);
      depth_ms.push_back(d_ms);
    }
    const double m = Median(matcher_ms), f = Median(features_ms), c = Median(confidence_ms), d = Median(depth_ms);
    out[EnumToString(mode)] = {{"matcher_ms", m},
                               {"sgbm_ms", m - f},
                               {"features_ms", f},
                               {"confidence_ms", c},
                               {"depth_ms", d},
                               {"confidence_depth_over_matcher", (c + d) / m},
                               {"confidence_depth_over_sgbm", (c + d) / (m - f)}};
  }
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
