// Pinhole intrinsics of a rectified (or undistorted) image and the rigid-transform alias used for
// poses. Camera frame: x right, y down, z forward. Poses are T_world_cam unless named otherwise.
#pragma once

#include <Eigen/Geometry>

namespace confmap {

using Transform = Eigen::Isometry3d;

struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  int width = 0, height = 0;              // pixels

  // Ray through pixel (u, v) with z = 1 (not unit length).
  Eigen::Vector3d Ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  Eigen::Vector3d Backproject(double u, double v, double depth) const { return Ray(u, v) * depth; }
  // Pixel coordinates of a camera-frame point; meaningful only for p.z() > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p) const {
    return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  }
  bool Contains(double u, double v) const {
    return u >= -0.5 && v >= -0.5 && u < width - 0.5 && v < height - 0.5;
  }
  // Throws confmap::Error naming `what` if a field is not positive / finite.
  void Validate(const char* what) const;
};

}  // namespace confmap
