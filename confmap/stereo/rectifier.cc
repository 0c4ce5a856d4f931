#include "confmap/stereo/rectifier.h"

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"

namespace confmap {

StereoRectifier::StereoRectifier(const StereoCalibration& calibration, cv::Size image_size,
                                 const RectifyOptions& options)
    : calibration_(calibration) {
  const StereoCalibration& c = calibration_;
  size_ = image_size.empty() ? c.cam0.size : image_size;
  if (size_.empty()) Fail("{}: no image size (the file does not give one and none was passed)", c.source);
  if (!c.cam0.size.empty() && c.cam0.size != size_)
    Fail("{}: calibrated for {}x{} images, got {}x{}", c.source, c.cam0.size.width, c.cam0.size.height, size_.width,
         size_.height);
  if (std::abs(c.T[0]) < std::abs(c.T[1]))
    Fail("{}: T = [{}, {}, {}] is a vertical rig; only side-by-side rigs are supported", c.source, c.T[0], c.T[1],
         c.T[2]);
  if (c.T[0] > 0)
    Fail("{}: T_x = {} > 0 puts cam1 left of cam0; cam0 must be the left camera (swap the cameras)", c.source, c.T[0]);
  if (!(options.alpha >= 0 && options.alpha <= 1))
    Fail("rectify.alpha: expected a number in [0, 1], got {}", options.alpha);

  const cv::Mat K0(c.cam0.K), K1(c.cam1.K), R(c.R), T(c.T);
  const cv::Mat D0(c.cam0.distortion, true), D1(c.cam1.distortion, true);
  cv::Mat Q;
  if (c.cam0.model == DistortionModel::kEquidistant) {
    // fisheye's `balance` plays alpha's part: 0 picks the longest focal length (crop), 1 the shortest.
    cv::fisheye::stereoRectify(K0, D0, K1, D1, size_, R, T, R1_, R2_, P1_, P2_, Q, cv::CALIB_ZERO_DISPARITY, size_,
                               options.alpha, 1.0);
    cv::fisheye::initUndistortRectifyMap(K0, D0, R1_, P1_, size_, CV_32FC1, map0x_, map0y_);
    cv::fisheye::initUndistortRectifyMap(K1, D1, R2_, P2_, size_, CV_32FC1, map1x_, map1y_);
  } else {
    cv::stereoRectify(K0, D0, K1, D1, size_, R, T, R1_, R2_, P1_, P2_, Q, cv::CALIB_ZERO_DISPARITY, options.alpha,
                      size_);
    cv::initUndistortRectifyMap(K0, D0, R1_, P1_, size_, CV_32FC1, map0x_, map0y_);
    cv::initUndistortRectifyMap(K1, D1, R2_, P2_, size_, CV_32FC1, map1x_, map1y_);
  }
  camera_.fx = P1_.at<double>(0, 0);
  camera_.fy = P1_.at<double>(1, 1);
  camera_.cx = P1_.at<double>(0, 2);
  camera_.cy = P1_.at<double>(1, 2);
  camera_.width = size_.width;
  camera_.height = size_.height;
  baseline_ = -P2_.at<double>(0, 3) / P2_.at<double>(0, 0);
  camera_.Validate((c.source + ": rectified camera").c_str());
  if (!(baseline_ > 0)) Fail("{}: rectification gave a non-positive baseline {}", c.source, baseline_);
}

std::pair<cv::Mat, cv::Mat> StereoRectifier::Rectify(const cv::Mat& left, const cv::Mat& right) const {
  if (left.size() != size_ || right.size() != size_)
    Fail("rectify: calibrated for {}x{} images, got left {}x{} and right {}x{}", size_.width, size_.height, left.cols,
         left.rows, right.cols, right.rows);
  std::pair<cv::Mat, cv::Mat> out;
  cv::remap(left, out.first, map0x_, map0y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, out.second, map1x_, map1y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

Transform StereoRectifier::T_cam0_rect() const {
  cv::Mat R1;
  R1_.convertTo(R1, CV_64F);
  Transform T = Transform::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R1.at<double>(c, r);
  return T;
}

std::vector<cv::Point2f> StereoRectifier::RectifyPoints(const std::vector<cv::Point2f>& raw, int camera) const {
  const CameraCalibration& cam = camera == 0 ? calibration_.cam0 : calibration_.cam1;
  const cv::Mat K(cam.K), D(cam.distortion, true);
  std::vector<cv::Point2f> out;
  if (raw.empty()) return out;
  if (cam.model == DistortionModel::kEquidistant)
    cv::fisheye::undistortPoints(raw, out, K, D, camera == 0 ? R1_ : R2_, camera == 0 ? P1_ : P2_);
  else
    cv::undistortPoints(raw, out, K, D, camera == 0 ? R1_ : R2_, camera == 0 ? P1_ : P2_);
  return out;
}

}  // namespace confmap
