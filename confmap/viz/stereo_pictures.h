// Pictures of one stereo frame for people and for other tools: false-colour images on the map's
// confidence scale, fixed-point 16-bit PNGs of float images, and the labelled panel `confmap
// stereo` writes. Owns: the colours, the scaling and the layout. Does not own: the matching
// (stereo/) or where the pictures go (jobs/stereo_pair.h).
#pragma once

#include <opencv2/core.hpp>

namespace confmap {

// False colour of a CV_32F image on the VIBGYOR scale, `lo` violet and `hi` red (lo > hi reverses
// the scale); NaN black.
cv::Mat FalseColour(const cv::Mat& values, float lo, float hi);

// A 16-bit PNG's pixels of value · scale (CV_16U); NaN and negatives as 0.
cv::Mat Fixed16(const cv::Mat& values, float scale);

// left | disparity over confidence | depth, each labelled, the float images in false colour
// between their 1st and 99th percentiles (confidence over [0, 1]).
cv::Mat StereoPanel(const cv::Mat& left, const cv::Mat& disparity, const cv::Mat& confidence, const cv::Mat& depth);

}  // namespace confmap
