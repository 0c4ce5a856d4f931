// Sub-pixel refinement of a disparity field by image alignment. SGBM's parabola fit on its
// aggregated cost locks disparities towards whole pixels and bends them on slanted surfaces: on
// the simulated tank lap its walls come out 0.04 px too near and its floor 0.2 px too far, 5 mm
// each way at 2–3 m, which no fusion rule averages away. A Gauss–Newton step on the photometric
// residual L(x, y) − R(x − d, y) over a window, taken on the whole field with box filters, pulls
// each disparity to where the images agree. On the real stereo suite it does not pay (the mean
// end-point error rises by 3–8%), so SgbmOptions leaves it off.
// Owns: the refinement. Does not own: matching (sgbm_matcher.h) or what the disparity feeds.
#pragma once

#include <opencv2/core.hpp>

namespace confmap {

// Refines `disparity` (CV_32F, NaN = none) of the rectified grey pair in place: each step
// solves for the shift δ that best aligns the window of (2·radius + 1)² pixels, and adds it where
// the window has texture along x, lies inside the image and spans disparities within one pixel
// (one surface). Residual and gradient are taken less their window means, so a brightness offset
// between the cameras is no shift. Steps larger than half a pixel are left out (the match itself
// is then in doubt, not its fraction). radius 0 does nothing.
void RefineDisparity(const cv::Mat& left_grey, const cv::Mat& right_grey, int radius, int iterations, cv::Mat& disparity);

}  // namespace confmap
