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

std::vector<BlockIndex> BlocksNearSurface(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Rays are sampled every `stride` pixels; each sample's band segment [q − τ, q + τ] is widened by
  // the gap to the next sampled ray plus one voxel, so no block the band crosses is missed.
  constexpr int kStride = 6;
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
      const Eigen::Vector3f ray(static_cast<float>((u - cam.cx) / cam.fx), static_cast<float>((v - cam.cy) / cam.fy), 1.0f);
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
