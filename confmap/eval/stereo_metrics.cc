#include "confmap/eval/stereo_metrics.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"
#include "confmap/eval/sparsification.h"
#include "confmap/stereo/pfm.h"

namespace confmap {
namespace {

// Some tools save a grey disparity as RGB (Middlebury 2006 does): three equal channels are that
// grey image; three that differ are not a disparity at all.
cv::Mat EqualChannels(const cv::Mat& raw, const std::string& path) {
  std::vector<cv::Mat> channels;
  cv::split(raw, channels);
  for (std::size_t k = 1; k < channels.size(); ++k) {
    const cv::Mat differ = channels[k] != channels[0];
    const int count = cv::countNonZero(differ);
    if (count == 0) continue;
    std::vector<cv::Point> where;
    cv::findNonZero(differ, where);
    Fail("{}: the ground-truth disparity has {} channels that differ at {} pixels (first at x={} y={}); expected "
         "one channel or three equal ones",
         path, raw.channels(), count, where.front().x, where.front().y);
  }
  return channels[0];
}

}  // namespace

cv::Mat ReadGroundTruthDisparity(const std::string& path, double scale) {
  if (!(scale > 0)) Fail("{}: the ground-truth scale must be positive, got {}", path, scale);
  cv::Mat raw;
  const bool pfm = path.size() >= 4 && path.compare(path.size() - 4, 4, ".pfm") == 0;
  if (pfm) {
    raw = ReadPfm(path);
  } else {
    if (!std::filesystem::is_regular_file(path)) Fail("{}: cannot read the ground-truth image (no such file)", path);
    raw = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (raw.empty()) Fail("{}: cannot read the ground-truth image", path);
  }
  if (raw.channels() == 3) raw = EqualChannels(raw, path);
  if (raw.channels() != 1)
    Fail("{}: expected a ground-truth disparity of one channel or three equal ones, got {} channels", path,
         raw.channels());
  cv::Mat gt;
  raw.convertTo(gt, CV_32F, 1.0 / scale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < gt.rows; ++y) {
    float* row = gt.ptr<float>(y);
    for (int x = 0; x < gt.cols; ++x)
      if (!std::isfinite(row[x]) || row[x] <= 0) row[x] = nan;
  }
  return gt;
}

StereoMetrics EvaluateDisparity(const cv::Mat& disparity, const cv::Mat& confidence, const cv::Mat& gt) {
  if (disparity.type() != CV_32F || gt.type() != CV_32F) Fail("eval-stereo: expected CV_32F disparities");
  if (disparity.size() != gt.size())
    Fail("eval-stereo: the disparity is {}x{} but the ground truth is {}x{}", disparity.cols, disparity.rows, gt.cols,
         gt.rows);
  if (!confidence.empty() && (confidence.type() != CV_32F || confidence.size() != gt.size()))
    Fail("eval-stereo: the confidence must be CV_32F and the ground truth's size");
  StereoMetrics m;
  std::size_t over2 = 0, over3 = 0, over4 = 0;
  double error_sum = 0;
  std::vector<float> bad, bad3, conf;
  for (int y = 0; y < gt.rows; ++y) {
    const float* g = gt.ptr<float>(y);
    const float* d = disparity.ptr<float>(y);
    const float* c = confidence.empty() ? nullptr : confidence.ptr<float>(y);
    for (int x = 0; x < gt.cols; ++x) {
      if (std::isnan(g[x])) continue;
      ++m.gt_pixels;
      if (!std::isfinite(d[x])) continue;
      ++m.estimated_pixels;
      const float error = std::abs(d[x] - g[x]);
      error_sum += error;
      over2 += error > 2.0f;
      over3 += error > 3.0f;
      over4 += error > 4.0f;
      if (c) {
        bad.push_back(error > 2.0f ? 1.0f : 0.0f);
        bad3.push_back(error > 3.0f ? 1.0f : 0.0f);
        conf.push_back(c[x]);
      }
    }
  }
  if (m.gt_pixels == 0) Fail("eval-stereo: the ground truth has no valid pixel");
  const double gt_n = static_cast<double>(m.gt_pixels), est_n = static_cast<double>(m.estimated_pixels);
  m.density = est_n / gt_n;
  m.bad2 = (gt_n - est_n + over2) / gt_n;
  m.bad3 = (gt_n - est_n + over3) / gt_n;
  m.bad4 = (gt_n - est_n + over4) / gt_n;
  if (m.estimated_pixels > 0) {
    m.epe = error_sum / est_n;
    m.bad2_est = over2 / est_n;
    m.bad3_est = over3 / est_n;
    if (!bad.empty()) {
      const Sparsification s = ComputeSparsification(bad, conf);
      m.auc = s.auc;
      m.auc_optimal = s.auc_optimal;
      m.auc_random = s.auc_random;
      // Ties in the confidence enter as their mean, where LAF-Net's percentile cut keeps every
      // sample tied at the threshold; for a confidence without large tie groups the two agree.
      const Sparsification s3 = ComputeSparsification(bad3, conf);
      m.auc_bad3 = TrapezoidArea(s3.curve);
      m.auc_bad3_optimal = OptimalBinaryArea(m.bad3_est);
      m.auc_bad3_random = m.bad3_est;
    }
  }
  return m;
}

}  // namespace confmap
