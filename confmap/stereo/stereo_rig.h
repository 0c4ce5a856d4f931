// The stereo rig as the stereo stage sees it. Owns: the one rule that says whether a calibrated
// pair is already rectified, the rectifier when it is not, and what depth and fusion need of the
// rectified pair: the left camera (f, cx, cy), the baseline B and T_cam0_rect, the rectified left
// camera in the raw cam0 frame. Built once per calibration and image size; copies share the remap
// tables. Does not own: reading calibration files (calibration.h), the remap itself (rectifier.h).
#pragma once

#include <memory>
#include <utility>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/stereo/calibration.h"
#include "confmap/stereo/rectifier.h"

namespace confmap {

class StereoRig {
 public:
  // The rig of a calibration for raw images of `image_size` (empty: the calibration's own size).
  // A rig that is already a rectified pinhole pair (IsRectified) is used as it is; any other goes
  // behind a StereoRectifier with `options`. Throws confmap::Error naming calibration.source when
  // there is no image size, the sizes disagree, or the rig cannot be rectified (rectifier.h).
  static StereoRig From(const StereoCalibration& calibration, cv::Size image_size = cv::Size(),
                        const RectifyOptions& options = RectifyOptions());
  // A pair known to be rectified: `camera` is the left camera, `baseline` metres (> 0).
  static StereoRig Rectified(const PinholeCamera& camera, double baseline);

  // True when the calibration describes a rectified pinhole pair: no distortion, parallel
  // cameras (R = I), the same intrinsics, and cam1 offset along −x only (tolerance 1e-9, since
  // such files hold the same numbers twice rather than estimates).
  static bool IsRectified(const StereoCalibration& calibration);

  // The rectified pair of a raw pair of size(); a rectified rig returns the images themselves.
  // Throws naming both sizes when an image has another size.
  std::pair<cv::Mat, cv::Mat> Rectify(const cv::Mat& left, const cv::Mat& right) const;

  const PinholeCamera& camera() const { return camera_; }  // the rectified left camera
  double baseline() const { return baseline_; }            // metres
  cv::Size size() const { return cv::Size(camera_.width, camera_.height); }  // raw = rectified size
  // x_cam0 = T_cam0_rect · x_rect: a raw cam0 pose times this is the pose the stereo stage sees.
  const Transform& T_cam0_rect() const { return T_cam0_rect_; }
  bool rectifies() const { return rectifier_ != nullptr; }  // false: the images are used as given
  const StereoRectifier* rectifier() const { return rectifier_.get(); }  // null when rectified

 private:
  StereoRig() = default;

  std::shared_ptr<const StereoRectifier> rectifier_;
  PinholeCamera camera_;
  double baseline_ = 0;
  Transform T_cam0_rect_ = Transform::Identity();
};

}  // namespace confmap
