// Rectification of a raw stereo pair into a row-aligned pinhole pair. Owns: the rectifying
// rotations and projections (OpenCV's stereoRectify, or fisheye::stereoRectify for equidistant
// lenses), the remap tables, built once per calibration and image size, and the rectified
// camera (f, cx, cy) and baseline B that depth needs. Does not own: reading calibration files.
#pragma once

#include <utility>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/stereo/calibration.h"

namespace confmap {

struct RectifyOptions {
  double alpha = 0.0;  // 0: crop to pixels valid in both views; 1: keep every source pixel
};

template <class V>
void VisitFields(V& v, RectifyOptions& o) {
  v("alpha", o.alpha);
}

class StereoRectifier {
 public:
  // `image_size` may be empty when the calibration states it. Throws confmap::Error for a rig
  // that is not side by side (|T_x| < |T_y|), has the right camera on the left (T_x > 0), or no
  // image size.
  StereoRectifier(const StereoCalibration& calibration, cv::Size image_size = cv::Size(),
                  const RectifyOptions& options = RectifyOptions());

  // Rectified copies of a raw pair of the calibrated size (bilinear remap).
  std::pair<cv::Mat, cv::Mat> Rectify(const cv::Mat& left, const cv::Mat& right) const;

  // Rectified pixel coordinates of raw points of camera 0 or 1.
  std::vector<cv::Point2f> RectifyPoints(const std::vector<cv::Point2f>& raw, int camera) const;

  const PinholeCamera& camera() const { return camera_; }  // the rectified left camera
  double baseline() const { return baseline_; }            // metres (units of the calibration's T)
  cv::Size size() const { return size_; }
  const cv::Mat& R1() const { return R1_; }  // rectified-from-raw rotation of camera 0 (OpenCV's R1)
  // The rectified left camera in the raw cam0 frame (x_cam0 = T_cam0_rect · x_rect; a rotation,
  // R1ᵀ): a pose of raw cam0 times this is the pose of the image the stereo stage sees.
  Transform T_cam0_rect() const;

 private:
  StereoCalibration calibration_;
  cv::Size size_;
  cv::Mat R1_, R2_, P1_, P2_;
  cv::Mat map0x_, map0y_, map1x_, map1y_;
  PinholeCamera camera_;
  double baseline_ = 0;
};

}  // namespace confmap
