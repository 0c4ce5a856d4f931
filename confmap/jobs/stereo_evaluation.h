// The stereo stage scored on rectified pairs with ground truth, as `confmap eval-stereo` runs it on
// one pair and `confmap eval-stereo-suite` on a manifest of them. Owns: reading a pair's files,
// the disparity range taken from the ground truth, running matcher and confidence with their
// timings, the manifest format, and the one JSON shape of a pair's scores.
// Does not own: the metrics (eval/stereo_metrics.h) or the stage itself (stereo/).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "confmap/eval/stereo_metrics.h"
#include "confmap/stereo/stereo.h"

namespace confmap {

struct StereoPairFiles {
  std::string name;             // for tables; may be empty for a single pair
  std::string left, right, gt;  // rectified images and the left view's ground-truth disparity
  double gt_scale = 1.0;        // ground-truth value per pixel of disparity
  std::string notes;
};

struct StereoPairScores {
  StereoMetrics metrics;
  int width = 0, height = 0;
  int num_disparities = 0;  // the search range used
  double matcher_ms = 0, features_ms = 0, confidence_ms = 0;
  std::string matcher;  // the matcher's name
};

// An image as stored (grey or colour; PNG, PPM/PGM, …). Throws naming the file.
cv::Mat ReadStereoImage(const std::string& path);

// Matches the pair with `options`, computes the configured confidence and scores both. With
// num_disparities 0 the search range is the ground truth's largest disparity, rounded up to a
// multiple of 16. Throws naming the file when a file is unreadable or sizes disagree.
StereoPairScores EvaluateStereoPair(const StereoPairFiles& pair, StereoOptions options, int num_disparities = 0);

// Every score of a pair under the key `confmap eval-stereo` prints it with.
nlohmann::json StereoScoresJson(const StereoPairScores& scores);

// A tab-separated manifest, one pair a line: name, left, right, gt, gt_scale and optional notes;
// '#' lines and blank lines are skipped, paths are relative to the manifest's folder. Throws with
// `<manifest>:<line>: ...` for a malformed line, a bad scale, a missing file or a repeated name.
std::vector<StereoPairFiles> ReadStereoManifest(const std::string& path);

}  // namespace confmap
