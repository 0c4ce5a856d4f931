// Stereo rig calibration as read from files. Owns: the rig's value type and the readers for the
// formats people already have: Kalibr camchain YAML (pinhole-radtan, pinhole-equidistant; also as
// OpenVINS writes it, with a `%YAML:1.0` line and T_imu_cam) and OpenCV stereo calibration YAML/XML
// (K1 D1 K2 D2 R T, or M1/M2 as OpenCV's stereo_calib sample writes them), with errors that name the
// file and field. Does not own: rectification (rectifier.h). docs/frames.md defines every frame.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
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
  // Kalibr's T_cam_imu of cam0 (x_cam0 = T_cam0_imu · x_imu), when the file relates the rig to an
  // IMU or body frame: Kalibr T_cam_imu, OpenVINS T_imu_cam (inverted), EuRoC T_BS (inverted).
  std::optional<Transform> T_cam0_imu;
  std::string source;  // the file it came from, for messages
};

// Reads either format, told apart by content: YAML whose root holds a `cam0:` map is Kalibr (a
// leading `%YAML` directive line is ignored), anything else the OpenCV stereo layout (K1, D1, K2,
// D2, R, T) as OpenCV FileStorage writes it, YAML or XML. Kalibr's cam1
// pose comes from T_cn_cnm1 (x_cam1 = T_cn_cnm1 · x_cam0) or, when the file has none, from both
// cameras' T_cam_imu / T_imu_cam. Throws confmap::Error naming the file and field: missing or
// malformed field, unknown distortion model, R not a rotation (any |RᵀR − I| entry or
// |det R − 1| over 1e-4).
StereoCalibration LoadStereoCalibration(const std::string& path);

// Throws naming c.source and the camera or field: non-positive or non-finite intrinsics, a
// distortion vector of the wrong length for its model, R not a rotation, a zero or non-finite
// baseline, or cameras with different lens models.
void ValidateStereoCalibration(const StereoCalibration& c);

// Writes OpenCV's FileStorage format (K1 D1 K2 D2 R T, image_width/image_height, distortion_model).
void SaveStereoCalibration(const std::string& path, const StereoCalibration& calibration);

// Throws naming `what` if R is not a rotation matrix.
void CheckRotation(const cv::Matx33d& R, const std::string& what);

}  // namespace confmap
