// Depth from outside confmap's stereo (a depth camera such as a ZED, or a network on a GPU) made
// ready for IntegrateDepth. Owns: depth units, the mapping of the confidence conventions such
// sources publish (core/confidence_convention.h) to the [0, 1] confidence the weightings use, and
// the stand-in confidence for depth that comes without one. Does not own: message or file formats
// (ros/, io/) or the fusion (tsdf/).
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "confmap/core/confidence_convention.h"

namespace confmap {

// What converting one frame found wrong, counted rather than thrown: a pixel is only a pixel.
struct DepthInputCounts {
  long long invalid_depth_pixels = 0;       // NaN, ±inf or negative depth, taken as no depth
  long long out_of_range_confidence = 0;    // confidence outside its convention's range, clamped
  long long invalid_confidence_pixels = 0;  // NaN confidence, taken as 0 (the pixel is not fused)

  void Add(const DepthInputCounts& o) {
    invalid_depth_pixels += o.invalid_depth_pixels;
    out_of_range_confidence += o.out_of_range_confidence;
    invalid_confidence_pixels += o.invalid_confidence_pixels;
  }
};

// Metres as CV_32F from 32FC1 metres (CV_32F) or 16UC1 millimetres (CV_16U, 0 = none), the
// depth_image_proc conventions. Non-finite and negative depth becomes 0 (none) and is counted.
// Throws confmap::Error naming `what` for any other type.
cv::Mat DepthInMetres(const cv::Mat& depth, const std::string& what, DepthInputCounts& counts);

// Confidence in [0, 1] (CV_32F) from a CV_32F image in `convention`; values outside the
// convention's range are clamped and counted, NaN becomes 0 and is counted. Throws naming `what`
// for a type other than CV_32F.
cv::Mat ConfidenceToUnit(const cv::Mat& confidence, ConfidenceConvention convention, const std::string& what,
                         DepthInputCounts& counts);

// The stand-in for depth without a confidence: how well each pixel agrees with its 3×3
// neighbourhood, c = 1 / (1 + (|z − median₃ₓ₃(z)| / (relative·z))²), 0 where the pixel or half
// its neighbours have no depth. A flying pixel at a depth edge, or a speckle, disagrees with its
// neighbours and gets little weight; a smooth surface gets nearly 1. `relative` is the depth
// difference, as a share of z, that halves the confidence (docs/depth_input.md).
cv::Mat DepthConsistencyConfidence(const cv::Mat& depth_metres, float relative = 0.01f);

}  // namespace confmap
