// RAFT-Stereo inference timings: the real-time configuration with 7 iterations and the default one
// with 32, at 640×480 and 720×544, random weights (the arithmetic does not depend on their values).
// Prints one JSON object with the median of the repeats per case.
//   raft_bench [--threads N] [--repeats R] [--cases realtime,default] [--precision float32|bfloat16]
//              [--left L --right R]
// Default input: the Middlebury Aloe pair from opencv-doc, resized to each size.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/timer.h"
#include "confmap/stereo/raft/raft_matcher.h"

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
  int threads = 2, repeats = 3;
  std::string cases = "realtime,default";
  RaftPrecision precision = RaftPrecision::kFloat32;
  std::string left_path = std::string(CONFMAP_OPENCV_SAMPLES_DIR) + "/aloeL.jpg";
  std::string right_path = std::string(CONFMAP_OPENCV_SAMPLES_DIR) + "/aloeR.jpg";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--cases")) cases = argv[i + 1];
    else if (!std::strcmp(argv[i], "--precision")) precision = EnumFromString<RaftPrecision>(argv[i + 1], "--precision");
    else if (!std::strcmp(argv[i], "--left")) left_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--right")) right_path = argv[i + 1];
  }
  const cv::Mat left_full = cv::imread(left_path), right_full = cv::imread(right_path);
  if (left_full.empty() || right_full.empty()) {
    std::fprintf(stderr, "raft_bench: cannot read %s / %s\n", left_path.c_str(), right_path.c_str());
    return 1;
  }
  if (!RaftAvailable()) {
    std::fprintf(stderr, "raft_bench: confmap was built without libtorch\n");
    return 1;
  }
  nlohmann::json out = {{"threads", threads},
                        {"repeats", repeats},
                        {"precision", EnumToString(precision)},
                        {"cases", nlohmann::json::array()}};
  for (RaftPreset preset : {RaftPreset::kRealtime, RaftPreset::kDefault}) {
    if (cases.find(EnumToString(preset)) == std::string::npos) continue;
    RaftModelConfig config = RaftPresetConfig(preset);
    config.precision = precision;
    const auto matcher = MakeRandomRaftMatcher(config, 0, threads);
    for (const cv::Size size : {cv::Size(640, 480), cv::Size(720, 544)}) {
      cv::Mat left, right;
      cv::resize(left_full, left, size, 0, 0, cv::INTER_AREA);
      cv::resize(right_full, right, size, 0, 0, cv::INTER_AREA);
      StereoMatch match;
      std::vector<double> total, network;
      for (int r = 0; r < repeats; ++r) {
        Timer timer;
        matcher->Match(left, right, match);
        total.push_back(timer.Seconds());
        network.push_back(match.matcher_ms / 1e3);
      }
      out["cases"].push_back({{"config", EnumToString(preset)},
                              {"iters", config.iters},
                              {"width", size.width},
                              {"height", size.height},
                              {"median_s", Median(total)},
                              {"features_s", match.features_ms / 1e3},
                              {"all_s", total}});
      std::fprintf(stderr, "raft_bench: %s %d iters %dx%d %s: %.2f s\n", EnumToString(preset).c_str(), config.iters,
                   size.width, size.height, EnumToString(precision).c_str(), Median(total));
    }
  }
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
