#include "confmap/stereo/stereo_rig.h"

#include <algorithm>
#include <cmath>

#include "confmap/core/error.h"

namespace confmap {

bool StereoRig::IsRectified(const StereoCalibration& c) {
  constexpr double kTolerance = 1e-9;
  auto zero = [](const std::vector<double>& d) {
    return std::all_of(d.begin(), d.end(), [](double x) { return std::abs(x) <= kTolerance; });
  };
  for (int i = 0; i < 9; ++i) {
    const double identity = i % 4 == 0 ? 1.0 : 0.0;
    if (std::abs(c.R.val[i] - identity) > kTolerance) return false;
    if (std::abs(c.cam0.K.val[i] - c.cam1.K.val[i]) > kTolerance) return false;
  }
  return zero(c.cam0.distortion) && zero(c.cam1.distortion) && std::abs(c.T[1]) <= kTolerance &&
         std::abs(c.T[2]) <= kTolerance && c.T[0] < 0;
}

StereoRig StereoRig::From(const StereoCalibration& calibration, cv::Size image_size, const RectifyOptions& options) {
  // Checked for every rig, not only those rectified here, so a bad value never waits for one.
  if (!(options.alpha >= 0 && options.alpha <= 1))
    Fail("rectify.alpha: expected a number in [0, 1], got {}", options.alpha);
  const StereoCalibration& c = calibration;
  if (!IsRectified(c)) {
    StereoRig rig;
    rig.rectifier_ = std::make_shared<const StereoRectifier>(c, image_size, options);
    rig.camera_ = rig.rectifier_->camera();
    rig.baseline_ = rig.rectifier_->baseline();
    rig.T_cam0_rect_ = rig.rectifier_->T_cam0_rect();
    return rig;
  }
  const cv::Size size = image_size.empty() ? c.cam0.size : image_size;
  if (size.empty()) Fail("{}: no image size (the file does not give one and none was passed)", c.source);
  if (!c.cam0.size.empty() && c.cam0.size != size)
    Fail("{}: calibrated for {}x{} images, got {}x{}", c.source, c.cam0.size.width, c.cam0.size.height, size.width,
         size.height);
  const cv::Matx33d& K = c.cam0.K;
  StereoRig rig = Rectified(PinholeCamera{K(0, 0), K(1, 1), K(0, 2), K(1, 2), size.width, size.height}, -c.T[0]);
  return rig;
}

StereoRig StereoRig::Rectified(const PinholeCamera& camera, double baseline) {
  camera.Validate("stereo rig: camera");
  if (!(std::isfinite(baseline) && baseline > 0)) Fail("stereo rig: the baseline must be positive metres, got {}", baseline);
  StereoRig rig;
  rig.camera_ = camera;
  rig.baseline_ = baseline;
  return rig;
}

std::pair<cv::Mat, cv::Mat> StereoRig::Rectify(const cv::Mat& left, const cv::Mat& right) const {
  if (rectifier_) return rectifier_->Rectify(left, right);
  if (left.size() != size() || right.size() != size())
    Fail("stereo pair: the rig is {}x{}, got left {}x{} and right {}x{}", camera_.width, camera_.height, left.cols,
         left.rows, right.cols, right.rows);
  return {left, right};
}

}  // namespace confmap
