// Per-pixel stereo confidence (DESIGN.md §1). Owns: the paper's measure
// C(x) = max(0, cos(fL(x), fR(x − d(x)))) on any matcher's feature maps, a left-right consistency
// term, and the named combinations of the two that the stereo stage can be configured with.
// Does not own: the features themselves (the matcher's), depth or the map's use of C.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/options.h"
#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

enum class ConfidenceMode {
  kCosine,         // "cosine": the paper's measure alone
  kCosineTimesLr,  // "cosine_x_lr": cosine · exp(−|d_L(x) − d_R(x − d_L(x))| / lr_scale)
  kLr,             // "lr": the left-right consistency term alone
};

template <>
struct EnumNames<ConfidenceMode> {
  static const std::vector<std::pair<ConfidenceMode, std::string>>& Get();
};

// Sparsification auc / auc_random on the Middlebury Aloe pair (full resolution, padded SGBM 3-way;
// lower is better): patch_gradient 5×5 dilation 3 gives cosine 0.153, cosine_x_lr 0.119; lr alone
// 0.213; zero_mean_patch 11×11 gives cosine 0.245, cosine_x_lr 0.142. cosine_x_lr costs a second
// SGBM pass (the right view); cosine alone with these features also clears the 0.20 bar.
struct ConfidenceOptions {
  ConfidenceMode mode = ConfidenceMode::kCosineTimesLr;  // chosen by sparsification AUC on Aloe
  float lr_scale = 1.0f;                                 // pixels of left-right disagreement per e-fold
};

template <class V>
void VisitFields(V& v, ConfidenceOptions& o) {
  v("mode", o.mode);
  v("lr_scale", o.lr_scale);
}

// Whether `mode` needs the right view's disparity from the matcher.
bool NeedsRightDisparity(ConfidenceMode mode);

// The paper's cosine similarity, CV_32F of the disparity's size, in [0, 1]; NaN where the
// disparity is NaN or the match x − d leaves the right image [0, W − 1]. Feature maps at stride s are sampled bilinearly at (x/s, y/s) and ((x − d)/s, y/s).
// A zero feature vector (a flat patch) gives 0. Throws confmap::Error if the maps disagree in
// channels or stride or do not cover the image.
cv::Mat CosineConfidence(const cv::Mat& disparity, const FeatureMap& left, const FeatureMap& right, int threads);

// exp(−|d_L(x) − d_R(round(x − d_L(x)))| / scale); NaN where d_L is invalid or the match leaves
// the right image, 0 where d_R there is invalid.
cv::Mat LeftRightConsistency(const cv::Mat& disparity, const cv::Mat& disparity_right, float scale);

// The configured confidence for a match (needs match.disparity_right for the lr modes).
cv::Mat ComputeConfidence(const StereoMatch& match, const ConfidenceOptions& options, int threads);

}  // namespace confmap
