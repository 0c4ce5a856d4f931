#include "confmap/jobs/stereo_evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"
#include "confmap/core/timer.h"

namespace confmap {

cv::Mat ReadStereoImage(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) Fail("{}: cannot read the image (no such file)", path);
  cv::Mat image = cv::imread(path, cv::IMREAD_ANYCOLOR);
  if (image.empty()) Fail("{}: cannot read the image", path);
  return image;
}

StereoPairScores EvaluateStereoPair(const StereoPairFiles& pair, StereoOptions options, int num_disparities) {
  const cv::Mat left = ReadStereoImage(pair.left), right = ReadStereoImage(pair.right);
  if (left.size() != right.size())
    Fail("{}: the right image is {}x{} but the left image {} is {}x{}", pair.right, right.cols, right.rows, pair.left,
         left.cols, left.rows);
  const cv::Mat gt = ReadGroundTruthDisparity(pair.gt, pair.gt_scale);
  if (gt.size() != left.size())
    Fail("{}: the ground truth is {}x{} but the images are {}x{}", pair.gt, gt.cols, gt.rows, left.cols, left.rows);
  if (num_disparities > 0) {
    options.sgbm.num_disparities = num_disparities;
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
  StereoPairScores s;
  s.confidence_ms = timer.Seconds() * 1e3;
  s.metrics = EvaluateDisparity(match.disparity, confidence, gt);
  s.width = left.cols;
  s.height = left.rows;
  s.num_disparities = options.sgbm.num_disparities;
  s.matcher_ms = match.matcher_ms;
  s.features_ms = match.features_ms;
  s.matcher = matcher->Name();
  return s;
}

nlohmann::json StereoScoresJson(const StereoPairScores& s) {
  const StereoMetrics& m = s.metrics;
  return {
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
      {"matcher_ms", s.matcher_ms},
      {"confidence_ms", s.confidence_ms},
      {"features_ms", s.features_ms},
      {"num_disparities", s.num_disparities},
      {"matcher", s.matcher},
  };
}

namespace {

std::vector<std::string> SplitTabs(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t tab = line.find('\t', begin);
    fields.push_back(line.substr(begin, tab == std::string::npos ? std::string::npos : tab - begin));
    if (tab == std::string::npos) return fields;
    begin = tab + 1;
  }
}

}  // namespace

std::vector<StereoPairFiles> ReadStereoManifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail("{}: cannot read the manifest", path);
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<StereoPairFiles> pairs;
  std::set<std::string> names;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const std::vector<std::string> f = SplitTabs(line);
    if (f.size() < 5 || f.size() > 6)
      Fail("{}:{}: expected 5 or 6 tab-separated fields (name left right gt gt_scale [notes]), got {}", path, number,
           f.size());
    StereoPairFiles pair;
    pair.name = f[0];
    if (pair.name.empty()) Fail("{}:{}: the name is empty", path, number);
    if (!names.insert(pair.name).second) Fail("{}:{}: the name '{}' appears twice", path, number, pair.name);
    char* end = nullptr;
    pair.gt_scale = std::strtod(f[4].c_str(), &end);
    if (f[4].empty() || *end != '\0' || !std::isfinite(pair.gt_scale) || pair.gt_scale <= 0)
      Fail("{}:{}: gt_scale '{}' is not a positive number", path, number, f[4]);
    const char* roles[] = {"left", "right", "gt"};
    std::string* files[] = {&pair.left, &pair.right, &pair.gt};
    for (int k = 0; k < 3; ++k) {
      if (f[k + 1].empty()) Fail("{}:{}: the {} file is empty", path, number, roles[k]);
      *files[k] = (folder / f[k + 1]).string();
      if (!std::filesystem::is_regular_file(*files[k]))
        Fail("{}:{}: the {} file {} does not exist", path, number, roles[k], *files[k]);
    }
    if (f.size() == 6) pair.notes = f[5];
    pairs.push_back(std::move(pair));
  }
  if (pairs.empty()) Fail("{}: the manifest lists no pair", path);
  return pairs;
}

}  // namespace confmap
