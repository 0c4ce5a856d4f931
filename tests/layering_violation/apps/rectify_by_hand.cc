// A deliberate layering violation, for the LayeringIncludes control tests only: a shell that reaches
// into a stage's internal/ folder and rectifies by itself instead of through StereoRig.
#include "confmap/tsdf/internal/frame_geometry.h"
#include "confmap/stereo/rectifier.h"

void RectifyByHand(const confmap::StereoCalibration& c) { confmap::StereoRectifier rectifier(c); }
