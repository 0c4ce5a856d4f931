#include "confmap/tsdf/tsdf_integrator.h"

#include <cmath>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"
#include "confmap/tsdf/block_set.h"
#include "confmap/tsdf/projective_integrator.h"
#include "confmap/tsdf/raycast_integrator.h"

namespace confmap {

const std::vector<std::pair<IntegratorKind, std::string>>& EnumNames<IntegratorKind>::Get() {
  static const std::vector<std::pair<IntegratorKind, std::string>> names{{IntegratorKind::kProjective, "projective"},
                                                                         {IntegratorKind::kRaycast, "raycast"}};
  return names;
}

const std::vector<std::pair<DistanceModel, std::string>>& EnumNames<DistanceModel>::Get() {
  static const std::vector<std::pair<DistanceModel, std::string>> names{{DistanceModel::kRay, "ray"},
                                                                        {DistanceModel::kPlane, "plane"}};
  return names;
}

void TsdfOptions::Validate(const std::string& context) const {
  auto positive = [&](float value, const char* name) {
    if (!(std::isfinite(value) && value > 0)) Fail("{}.{}: must be a positive number, got {}", context, name, value);
  };
  positive(voxel_size, "voxel_size");
  positive(truncation, "truncation");
  positive(max_depth, "max_depth");
  positive(max_weight, "max_weight");
  if (voxels_per_side < 2 || voxels_per_side > 64) Fail("{}.voxels_per_side: must be in [2, 64], got {}", context, voxels_per_side);
  if (truncation < voxel_size) Fail("{}.truncation: must be at least one voxel ({} m), got {}", context, voxel_size, truncation);
  if (!(min_depth >= 0 && min_depth < max_depth))
    Fail("{}.min_depth: must be in [0, max_depth = {}), got {}", context, max_depth, min_depth);
  if (threads < 0) Fail("{}.threads: must be 0 (all cores) or positive, got {}", context, threads);
}

void DepthFrame::Validate() const {
  camera.Validate("depth frame camera");
  if (depth.type() != CV_32F) Fail("depth image: expected 32-bit float metres");
  if (depth.cols != camera.width || depth.rows != camera.height)
    Fail("depth image: size {}x{} does not match the camera's {}x{}", depth.cols, depth.rows, camera.width, camera.height);
  if (!confidence.empty() && (confidence.type() != CV_32F || confidence.size() != depth.size()))
    Fail("confidence image: expected 32-bit float of size {}x{}", depth.cols, depth.rows);
  if (!intensity.empty() && (intensity.type() != CV_8U || intensity.size() != depth.size()))
    Fail("intensity image: expected 8-bit grey of size {}x{}", depth.cols, depth.rows);
}

std::unique_ptr<TsdfIntegrator> MakeTsdfIntegrator(const TsdfOptions& options) {
  options.Validate();
  switch (options.integrator) {
    case IntegratorKind::kProjective:
      return std::make_unique<ProjectiveIntegrator>(options);
    case IntegratorKind::kRaycast:
      return std::make_unique<RaycastIntegrator>(options);
  }
  Fail("tsdf.integrator: unknown kind");
}

cv::Mat EstimateSurfaceNormals(const DepthFrame& frame, const TsdfOptions& options) {
  const PinholeCamera& cam = frame.camera;
  if (options.distance == DistanceModel::kRay) return {};
  cv::Mat normal_image(cam.height, cam.width, CV_32FC3, cv::Scalar(0, 0, 0));
  auto valid = [&](float z) { return z >= options.min_depth && z <= options.max_depth; };
  // Depth at (u, v) or NaN; out-of-image and invalid pixels are NaN.
  auto depth_at = [&](int u, int v) {
    if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return NAN;
    const float z = frame.depth.ptr<float>(v)[u];
    return valid(z) ? z : NAN;
  };
  // The tangent along one image axis from central differences, one-sided at borders and beside
  // holes; depth jumps larger than 5% are occlusion edges, not surfaces.
  auto tangent = [&](int u, int v, int du, int dv, float z, Eigen::Vector3f& out) {
    const float za = depth_at(u - du, v - dv), zb = depth_at(u + du, v + dv);
    const bool a_ok = !std::isnan(za) && std::abs(za - z) < 0.05f * z;
    const bool b_ok = !std::isnan(zb) && std::abs(zb - z) < 0.05f * z;
    if (!a_ok && !b_ok) return false;
    const Eigen::Vector3f pa = a_ok ? cam.Backproject(u - du, v - dv, za).cast<float>() : cam.Backproject(u, v, z).cast<float>();
    const Eigen::Vector3f pb = b_ok ? cam.Backproject(u + du, v + dv, zb).cast<float>() : cam.Backproject(u, v, z).cast<float>();
    out = pb - pa;
    return true;
  };
  ParallelFor(cam.height, options.threads, [&](std::size_t row) {
    const int v = static_cast<int>(row);
    float* normals = normal_image.ptr<float>(v);
    for (int u = 0; u < cam.width; ++u) {
      const float z = depth_at(u, v);
      if (std::isnan(z)) continue;
      Eigen::Vector3f tu, tv;
      if (!tangent(u, v, 1, 0, z, tu) || !tangent(u, v, 0, 1, z, tv)) continue;
      const Eigen::Vector3f normal = tu.cross(tv);
      const float norm = normal.norm();
      if (norm <= 0) continue;
      const Eigen::Vector3f ray = cam.Ray(u, v).cast<float>().normalized();
      const float cos_theta = normal.dot(ray) / norm;
      const Eigen::Vector3f facing = (cos_theta < 0 ? normal : Eigen::Vector3f(-normal)) / norm;
      for (int k = 0; k < 3; ++k) normals[3 * u + k] = facing[k];
    }
  });
  return normal_image;
}

std::vector<BlockIndex> BlocksNearSurface(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Rays are sampled every `stride` pixels; each sample's band segment [q − τ, q + τ] is widened by
  // the gap to the next sampled ray plus one voxel, so no block the band crosses is missed.
  constexpr int kStride = 4;
  const PinholeCamera& cam = frame.camera;
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float inv_block = 1.0f / geometry.block_size();
  const float fmin = static_cast<float>(std::min(cam.fx, cam.fy));
  BlockSet set;
  auto add_blocks = [&](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
    const Eigen::Vector3i b0 = (lo * inv_block).array().floor().cast<int>();
    const Eigen::Vector3i b1 = (hi * inv_block).array().floor().cast<int>();
    for (int z = b0.z(); z <= b1.z(); ++z)
      for (int y = b0.y(); y <= b1.y(); ++y)
        for (int x = b0.x(); x <= b1.x(); ++x) set.Insert({x, y, z});
  };
  for (int v = kStride / 2; v < cam.height; v += kStride) {
    const float* row = frame.depth.ptr<float>(v);
    for (int u = kStride / 2; u < cam.width; u += kStride) {
      const float z = row[u];
      if (!(z >= options.min_depth && z <= options.max_depth)) continue;
      const Eigen::Vector3f ray = cam.Ray(u, v).cast<float>();
      const Eigen::Vector3f dir = R * ray.normalized();
      const Eigen::Vector3f q = R * (ray * z) + t;
      const float margin = kStride * z / fmin + geometry.voxel_size();
      const Eigen::Vector3f a = q - options.truncation * dir, b = q + options.truncation * dir;
      add_blocks(a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin);
    }
  }
  return set.Sorted();
}

}  // namespace confmap
