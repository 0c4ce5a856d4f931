// Surface normals from a depth image, evaluated only at the pixels that need one (the kPlane
// distance model): the cross product of the tangents to the back-projected neighbours.
#pragma once

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"

namespace confmap::internal {

class DepthNormals {
 public:
  DepthNormals(const cv::Mat& depth, const PinholeCamera& cam, float min_depth, float max_depth)
      : depth_(depth), a_(cam.width), b_(cam.height), width_(cam.width), height_(cam.height), lo_(min_depth), hi_(max_depth) {
    // The back-projection's per-column and per-row factors, divided once per frame rather than
    // six times per normal.
    const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
    const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
    for (int u = 0; u < width_; ++u) a_[u] = (u - cx) / fx;
    for (int v = 0; v < height_; ++v) b_[v] = (v - cy) / fy;
  }

  // Unit normal at pixel (u, v), camera frame, facing the camera. Central differences where both
  // neighbours are usable, one-sided where one is; a neighbour is usable if valid and within 5% of
  // the centre's depth (else it is across an occlusion edge). False if no normal can be formed.
  bool At(int u, int v, float normal[3]) const {
    const float* mid = depth_.ptr<float>(v);
    const float z = mid[u];
    if (!(z >= lo_ && z <= hi_)) return false;
    const float* up = v > 0 ? depth_.ptr<float>(v - 1) : nullptr;
    const float* down = v + 1 < height_ ? depth_.ptr<float>(v + 1) : nullptr;
    const bool l = u > 0 && Usable(mid[u - 1], z), r = u + 1 < width_ && Usable(mid[u + 1], z);
    const bool t = up && Usable(up[u], z), d = down && Usable(down[u], z);
    if (!(l || r) || !(t || d)) return false;
    const int u0 = l ? u - 1 : u, u1 = r ? u + 1 : u, v0 = t ? v - 1 : v, v1 = d ? v + 1 : v;
    const float zl = l ? mid[u - 1] : z, zr = r ? mid[u + 1] : z, zt = t ? up[u] : z, zd = d ? down[u] : z;
    // Back-projection: P(u, v, z) = z·(A(u), B(v), 1).
    const float au = A(u), bv = B(v);
    const float tux = zr * A(u1) - zl * A(u0), tuy = (zr - zl) * bv, tuz = zr - zl;
    const float tvx = (zd - zt) * au, tvy = zd * B(v1) - zt * B(v0), tvz = zd - zt;
    const float nx = tuy * tvz - tuz * tvy, ny = tuz * tvx - tux * tvz, nz = tux * tvy - tuy * tvx;
    const float norm2 = nx * nx + ny * ny + nz * nz;
    if (!(norm2 > 0.0f)) return false;
    const float scale = (nx * au + ny * bv + nz > 0 ? -1.0f : 1.0f) / std::sqrt(norm2);  // against the ray
    normal[0] = nx * scale;
    normal[1] = ny * scale;
    normal[2] = nz * scale;
    return true;
  }

 private:
  bool Usable(float zn, float z) const { return zn >= lo_ && zn <= hi_ && std::abs(zn - z) < 0.05f * z; }
  float A(int u) const { return a_[u]; }
  float B(int v) const { return b_[v]; }

  const cv::Mat& depth_;
  std::vector<float> a_, b_;  // (u − cx)/fx, (v − cy)/fy
  int width_, height_;
  float lo_, hi_;
};

}  // namespace confmap::internal
