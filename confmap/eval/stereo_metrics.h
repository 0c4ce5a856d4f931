// Disparity accuracy and confidence quality against ground truth, as `confmap eval-stereo`
// reports them. Owns: reading a ground-truth disparity image, the end-point and bad-pixel rates,
// and the sparsification scores of a confidence: ours (bad-2 indicator, mean of the curve) and the
// literature's (bad-3 indicator, trapezoid area, closed-form optimum).
// Does not own: matching or confidence (stereo/), the sparsification arithmetic (sparsification.h).
#pragma once

#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

namespace confmap {

struct StereoMetrics {
  double epe = 0;       // mean |d − d_gt| over ground-truth-valid pixels with an estimate, pixels
  double bad2 = 0;      // share of ground-truth-valid pixels with no estimate or error > 2 px
  double bad3 = 0;      // the same, > 3 px
  double bad4 = 0;      // the same, > 4 px
  double bad2_est = 0;  // share of ground-truth-valid estimated pixels with error > 2 px
  double bad3_est = 0;  // the same, > 3 px: the b3 of the confidence literature
  double density = 0;   // share of ground-truth-valid pixels with an estimate
  double auc = 0, auc_optimal = 0, auc_random = 0;  // sparsification of the bad-2 indicator; 0 without confidence
  // The protocol of Poggi et al. (TPAMI 2021) and LAF-Net over the estimated pixels: the bad-3 rate
  // of the most confident 5 %, 10 %, … 100 %, integrated by TrapezoidArea; the optimum
  // b3 + (1 − b3)·ln(1 − b3) and random = b3 are areas from density 0. 0 without confidence.
  double auc_bad3 = 0, auc_bad3_optimal = 0, auc_bad3_random = 0;
  std::size_t gt_pixels = 0, estimated_pixels = 0;
};

// Ground-truth disparity (CV_32F pixels, NaN unknown) from an image whose value / scale is the
// disparity and 0 (or a non-finite value) means unknown: 8/16-bit PNG, PGM or PFM, grey or with three
// equal channels. Throws naming the file.
cv::Mat ReadGroundTruthDisparity(const std::string& path, double scale);

// `disparity` and `confidence` CV_32F of the ground truth's size (NaN = no estimate / none);
// confidence may be empty. Estimated pixels without a confidence rank as least confident.
StereoMetrics EvaluateDisparity(const cv::Mat& disparity, const cv::Mat& confidence, const cv::Mat& gt);

}  // namespace confmap
