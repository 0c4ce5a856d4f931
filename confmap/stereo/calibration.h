// Stereo rig calibration as read from files. Owns: the rig's value type and the readers for the
// formats people already have: Kalibr camchain YAML (pinhole-radtan, pinhole-equidistant) and
// OpenCV stereo calibration YAML/XML (K1 D1 K2 D2 R T, or M1/M2 as OpenCV's stereo_calib sample
// writes them), with errors that name the file and field. Does not own: rectification (rectifier.h).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/options.h"

namespace confmap {

enum class DistortionModel { kRadtan, kEquidistant };

template <>
struct EnumNames<DistortionModel> {
  static const std::vector<std::pair<DistortionModel, std::string>>& Get();
};

struct CameraCalibration {
  cv::Matx33d K = cv::Matx33d::eye();
  std::vector<double> distortion;  // radtan: k1 k2 p1 p2 [k3 …] (OpenCV order); equidistant: k1..k4
  DistortionModel model = DistortionModel::kRadtan;
  cv::Size size;                   // image size in pixels; empty if the file does not say
};

// Camera 1 (right) relative to camera 0 (left): x_cam1 = R · x_cam0 + T, T in metres.
struct StereoCalibration {
  CameraCalibration cam0, cam1;
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d T;
  std::string source;  // the file it came from, for messages
};

// Reads either format, told apart by content (a `cam0:` map is Kalibr; `%YAML:1.0` or XML is
// OpenCV). Throws confmap::Error naming the file and field: missing or malformed field, unknown
// distortion model, R not a rotation (any |RᵀR − I| entry or |det R − 1| over 1e-4).
StereoCalibration LoadStereoCalibration(const std::string& path);

// Writes OpenCV's FileStorage format (K1 D1 K2 D2 R T, image_width/image_height, distortion_model).
void SaveStereoCalibration(const std::string& path, const StereoCalibration& calibration);

// Throws naming `what` if R is not a rotation matrix.
void CheckRotation(const cv::Matx33d& R, const std::string& what);

}  // namespace confmap
