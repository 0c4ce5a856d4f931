// Per-pixel stereo confidence. Owns: the paper's measure C(x) = max(0, cos(fL(x), fR(x − d(x))))
// on any matcher's feature maps, a left-right consistency term, disparity agreement (how many
// neighbours share a pixel's disparity), and the named combinations of these cues that the stereo
// stage can be configured with. Does not own: the features themselves (the matcher's), depth or
// the map's use of C. docs/confidence.md has the measurements behind the default.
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
  kAgreement,      // "agreement": disparity agreement alone (AgreementConfidence); needs no right view
  kCombined,       // "combined": cosine^cosine_exponent · lr · agreement
};

template <>
struct EnumNames<ConfidenceMode> {
  static const std::vector<std::pair<ConfidenceMode, std::string>>& Get();
};

struct ConfidenceOptions {
  ConfidenceMode mode = ConfidenceMode::kCombined;  // chosen by the real stereo suite (docs/confidence.md)
  float lr_scale = 1.0f;                            // pixels of left-right disagreement per e-fold
  float agreement_tolerance = 1.0f;  // pixels: a neighbour agrees when its disparity is this close to the centre's
  int agreement_radius = 5;          // the square agreement window is (2r + 1)² pixels
  int agreement_line_radius = 15;    // the row and column agreement segments are 2r + 1 pixels
  float square_agreement_exponent = 0.25f;  // weight of the square window against the better segment
  // combined: weight of the paper's cosine; 0 (the realtime preset's) computes no features, the
  // quality preset's 0.1 does (pipeline/presets.h)
  float cosine_exponent = 0.0f;
};

template <class V>
void VisitFields(V& v, ConfidenceOptions& o) {
  v("mode", o.mode);
  v("lr_scale", o.lr_scale);
  v("agreement_tolerance", o.agreement_tolerance);
  v("agreement_radius", o.agreement_radius);
  v("agreement_line_radius", o.agreement_line_radius);
  v("square_agreement_exponent", o.square_agreement_exponent);
  v("cosine_exponent", o.cosine_exponent);
}

// Whether `mode` needs the right view's disparity from the matcher.
bool NeedsRightDisparity(ConfidenceMode mode);

// Whether the confidence compares feature vectors (the paper's cosine is part of it).
bool NeedsFeatures(const ConfidenceOptions& options);

// Throws confmap::Error naming the field of `options` that is out of range.
void ValidateConfidenceOptions(const ConfidenceOptions& options);

// The paper's cosine similarity, CV_32F of the disparity's size, in [0, 1]; NaN where the
// disparity is NaN or the match x − d leaves the right image [0, W − 1]. Feature maps at stride s are sampled bilinearly at (x/s, y/s) and ((x − d)/s, y/s).
// A zero feature vector (a flat patch) gives 0. Maps computed on demand (FeatureMap::rows) give
// the same cosine up to rounding. Throws confmap::Error if the maps disagree in channels or
// stride, do not cover the image, or only one of them is computed on demand.
cv::Mat CosineConfidence(const cv::Mat& disparity, const FeatureMap& left, const FeatureMap& right, int threads);

// exp(−|d_L(x) − d_R(round(x − d_L(x)))| / scale); NaN where d_L is invalid or the match leaves
// the right image, 0 where d_R there is invalid.
cv::Mat LeftRightConsistency(const cv::Mat& disparity, const cv::Mat& disparity_right, float scale, int threads);

// Disparity agreement (Hu and Mordohai's DA): the share of the in-image pixels of the
// (2·radius_x + 1) × (2·radius_y + 1) window around x whose disparity lies within `tolerance` of
// d(x) (invalid neighbours disagree); NaN where d(x) is NaN. Wrong disparities are islands that
// few neighbours share; right ones sit on surfaces that many do.
cv::Mat DisparityAgreement(const cv::Mat& disparity, int radius_x, int radius_y, float tolerance, int threads);

// max(DA over a row segment, DA over a column segment) · DA over a square^square_agreement_exponent.
// The better segment tolerates slanted surfaces (a road, a floor, a wall seen at a grazing angle:
// the disparity is constant along one image direction but not in a square); the square window
// separates fine detail from noise. NaN where the disparity is NaN or its match leaves the right image.
cv::Mat AgreementConfidence(const cv::Mat& disparity, const ConfidenceOptions& options, int threads);

// The configured confidence for a match (needs match.disparity_right for the lr modes).
cv::Mat ComputeConfidence(const StereoMatch& match, const ConfidenceOptions& options, int threads);

}  // namespace confmap
