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
  if (!(std::isfinite(free_space_weight) && free_space_weight > 0))
    Fail("{}.free_space_weight: must be a positive weight, got {}", context, free_space_weight);
  if (!(std::isfinite(free_space_distance) && free_space_distance >= 0))
    Fail("{}.free_space_distance: must be 0 (the whole ray) or a positive number of metres, got {}", context,
         free_space_distance);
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
  // half the gap to the neighbouring sampled rays plus half a voxel diagonal, so no block the band
  // crosses is missed.
  constexpr int kStride = 8;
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
      // Any band point is within half a sample spacing of a sampled ray on each image axis, and
      // a voxel reaches half its diagonal beyond its centre.
      const float margin = 0.71f * kStride * z / fmin + 0.87f * geometry.voxel_size();
      const Eigen::Vector3f a = q - options.truncation * dir, b = q + options.truncation * dir;
      add_blocks(a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin);
    }
  }
  return set.Sorted();
}

std::vector<BlockIndex> BlocksInFreeSpace(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // As BlocksNearSurface, on a sparser grid of rays: each ray from its start to q − τ is cut into
  // pieces of half a block, and each piece's box is widened by the gap to the next sampled ray at
  // its far end plus one voxel.
  constexpr int kStride = 8;
  const PinholeCamera& cam = frame.camera;
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float inv_block = 1.0f / geometry.block_size();
  const float fmin = static_cast<float>(std::min(cam.fx, cam.fy));
  const float piece = 0.5f * geometry.block_size();
  BlockSet set;
  for (int v = kStride / 2; v < cam.height; v += kStride) {
    const float* row = frame.depth.ptr<float>(v);
    for (int u = kStride / 2; u < cam.width; u += kStride) {
      const float z = row[u];
      if (!(z >= options.min_depth && z <= options.max_depth)) continue;
      const Eigen::Vector3f ray(static_cast<float>((u - cam.cx) / cam.fx), static_cast<float>((v - cam.cy) / cam.fy), 1.0f);
      const float ray_norm = ray.norm();
      const Eigen::Vector3f dir = R * (ray / ray_norm);
      const float range = z * ray_norm;
      const float end = range - options.truncation;
      float s = options.free_space_distance > 0 ? std::max(0.0f, range - options.free_space_distance) : 0.0f;
      for (; s < end; s += piece) {
        const float e = std::min(s + piece, end);
        const Eigen::Vector3f a = t + s * dir, b = t + e * dir;
        const float margin = kStride * (e / ray_norm) / fmin + geometry.voxel_size();
        const Eigen::Vector3i b0 = ((a.cwiseMin(b).array() - margin) * inv_block).floor().cast<int>();
        const Eigen::Vector3i b1 = ((a.cwiseMax(b).array() + margin) * inv_block).floor().cast<int>();
        for (int bz = b0.z(); bz <= b1.z(); ++bz)
          for (int by = b0.y(); by <= b1.y(); ++by)
            for (int bx = b0.x(); bx <= b1.x(); ++bx) set.Insert({bx, by, bz});
      }
    }
  }
  return set.Sorted();
}

std::size_t MarkFreeSpace(const DepthFrame& frame, const std::vector<TsdfLayer::BlockType*>& blocks, const GridGeometry& g,
                          const TsdfOptions& o) {
  const Transform T_cam_world = frame.T_world_cam.inverse();
  const Eigen::Matrix3f R = T_cam_world.rotation().cast<float>();
  const Eigen::Vector3f t = T_cam_world.translation().cast<float>();
  const PinholeCamera& cam = frame.camera;
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float u_max = cam.width - 0.5f, v_max = cam.height - 0.5f;
  const int n = g.voxels_per_side();
  const float mu = g.voxel_size(), tau = o.truncation;
  const bool has_confidence = !frame.confidence.empty();
  std::vector<std::size_t> marked(blocks.size(), 0);
  ParallelFor(blocks.size(), o.threads, [&](std::size_t bi) {
    TsdfLayer::BlockType& block = *blocks[bi];
    const Eigen::Vector3f origin = g.BlockOrigin(block.index());
    const Eigen::Vector3f dx = R.col(0) * mu;
    std::size_t count = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y) {
        const Eigen::Vector3f row_start = R * (origin + Eigen::Vector3f(0.5f * mu, (y + 0.5f) * mu, (z + 0.5f) * mu)) + t;
        TsdfVoxel* voxel = &block.voxel(n * (y + n * z));
        for (int x = 0; x < n; ++x, ++voxel) {
          if (voxel->weight > 0.0f) continue;
          const Eigen::Vector3f p = row_start + dx * static_cast<float>(x);
          if (p.z() <= 1e-3f) continue;
          const float inv_z = 1.0f / p.z();
          const float uf = fx * p.x() * inv_z + cx, vf = fy * p.y() * inv_z + cy;
          if (!(uf >= -0.5f && vf >= -0.5f && uf < u_max && vf < v_max)) continue;
          const int u = static_cast<int>(uf + 0.5f), v = static_cast<int>(vf + 0.5f);
          const float depth = frame.depth.ptr<float>(v)[u];
          if (!(depth >= o.min_depth && depth <= o.max_depth)) continue;
          const float along = (depth - p.z()) * p.norm() * inv_z;
          if (along <= tau || (o.free_space_distance > 0 && along > o.free_space_distance)) continue;
          if (has_confidence && !(frame.confidence.ptr<float>(v)[u] >= 0.0f)) continue;  // NaN: no confidence
          MarkFree(*voxel, o);
          ++count;
        }
      }
    if (count > 0) block.updated = true;
    marked[bi] = count;
  });
  std::size_t total = 0;
  for (std::size_t m : marked) total += m;
  return total;
}

}  // namespace confmap
