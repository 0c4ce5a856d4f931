#include "confmap/tsdf/projective_integrator.h"

#include <atomic>
#include <cmath>

#include "confmap/core/parallel.h"
#include "confmap/tsdf/surface_normal.h"

namespace confmap {
namespace {

// Whether a block's bounding sphere can reach the frustum between the camera and max_depth.
bool BlockMayBeVisible(const Eigen::Vector3f& center_cam, float radius, const PinholeCamera& cam, float max_depth) {
  const float z = center_cam.z();
  if (z + radius <= 0.0f || z - radius > max_depth) return false;
  if (z <= radius) return true;  // straddles the image plane: keep it, the voxel loop decides
  const float u = static_cast<float>(cam.fx) * center_cam.x() / z + static_cast<float>(cam.cx);
  const float v = static_cast<float>(cam.fy) * center_cam.y() / z + static_cast<float>(cam.cy);
  // Radius in pixels, grown for the perspective of a sphere seen off-axis.
  const float r_px = static_cast<float>(std::max(cam.fx, cam.fy)) * radius / (z - radius) * 1.5f;
  return u > -r_px && v > -r_px && u < cam.width + r_px && v < cam.height + r_px;
}

struct Candidate {
  TsdfLayer::BlockType* block;
  bool near_surface;  // else only its inside voxels (carving) and never-observed voxels (free space) can change
  bool free_space;    // crossed by viewing rays in front of the band (allocate_free_space)
};

}  // namespace

IntegrationStats ProjectiveIntegrator::Integrate(const DepthFrame& frame, TsdfLayer& layer) const {
  frame.Validate();
  const GridGeometry& g = layer.geometry();
  const TsdfOptions& o = options_;
  IntegrationStats stats;

  const bool plane_model = o.distance == DistanceModel::kPlane;
  const DepthNormals normals(frame.depth, frame.camera, o.min_depth, o.max_depth);
  std::vector<Candidate> blocks;
  for (const BlockIndex& index : BlocksNearSurface(frame, g, o)) {
    const bool existed = layer.Find(index) != nullptr;
    TsdfLayer::BlockType& block = layer.Allocate(index);
    if (!existed) ++stats.blocks_allocated;
    blocks.push_back({&block, true, false});
  }
  const std::size_t near_count = blocks.size();
  std::vector<BlockIndex> near_indices;
  for (std::size_t i = 0; i < near_count; ++i) near_indices.push_back(blocks[i].block->index());
  std::vector<BlockIndex> free_indices;
  if (o.allocate_free_space) {
    free_indices = BlocksInFreeSpace(frame, g, o);
    for (const BlockIndex& index : free_indices) {
      if (std::binary_search(near_indices.begin(), near_indices.end(), index)) continue;
      const bool existed = layer.Find(index) != nullptr;
      TsdfLayer::BlockType& block = layer.Allocate(index);
      if (!existed) ++stats.blocks_allocated;
      blocks.push_back({&block, false, true});
    }
  }
  const Transform T_cam_world = frame.T_world_cam.inverse();
  const Eigen::Matrix3f R = T_cam_world.rotation().cast<float>();
  const Eigen::Vector3f t = T_cam_world.translation().cast<float>();
  if (o.carving) {
    const float half = 0.5f * g.block_size();
    const float radius = half * std::sqrt(3.0f);
    for (const BlockIndex& index : layer.SortedIndices()) {
      TsdfLayer::BlockType* block = layer.Find(index);
      if (!block->holds_inside || std::binary_search(near_indices.begin(), near_indices.end(), index) ||
          std::binary_search(free_indices.begin(), free_indices.end(), index))
        continue;
      const Eigen::Vector3f center = g.BlockOrigin(index) + Eigen::Vector3f::Constant(half);
      if (BlockMayBeVisible(R * center + t, radius, frame.camera, o.max_depth + o.truncation))
        blocks.push_back({block, false, false});
    }
  }

  const PinholeCamera& cam = frame.camera;
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float u_max = cam.width - 0.5f, v_max = cam.height - 0.5f;
  const int n = g.voxels_per_side();
  const float mu = g.voxel_size(), tau = o.truncation;
  const bool has_confidence = !frame.confidence.empty(), has_intensity = !frame.intensity.empty();
  std::atomic<std::size_t> voxels_updated{0}, blocks_updated{0};
  const uchar* depth_data = frame.depth.data;
  const std::size_t depth_step = frame.depth.step;
  auto depth_row = [&](int v) { return reinterpret_cast<const float*>(depth_data + v * depth_step); };

  ParallelFor(blocks.size(), o.threads, [&](std::size_t bi) {
    TsdfLayer::BlockType& block = *blocks[bi].block;
    const bool near_surface = blocks[bi].near_surface, free_space = blocks[bi].free_space;
    const Eigen::Vector3f origin = g.BlockOrigin(block.index());
    const Eigen::Vector3f dx = R.col(0) * mu;
    std::size_t updated = 0;
    for (int z = 0; z < n; ++z) {
      for (int y = 0; y < n; ++y) {
        const Eigen::Vector3f row_start = R * (origin + Eigen::Vector3f(0.5f * mu, (y + 0.5f) * mu, (z + 0.5f) * mu)) + t;
        TsdfVoxel* voxel = &block.voxel(n * (y + n * z));
        for (int x = 0; x < n; ++x, ++voxel) {
          if (!near_surface && !(voxel->weight > 0.0f && voxel->distance < 0.0f) && !(free_space && voxel->weight <= 0.0f))
            continue;
          const Eigen::Vector3f p = row_start + dx * static_cast<float>(x);
          if (p.z() <= 1e-3f) continue;
          const float inv_z = 1.0f / p.z();
          const float uf = fx * p.x() * inv_z + cx, vf = fy * p.y() * inv_z + cy;
          if (!(uf >= -0.5f && vf >= -0.5f && uf < u_max && vf < v_max)) continue;
          const int u = static_cast<int>(uf + 0.5f), v = static_cast<int>(vf + 0.5f);  // nearest pixel
          const float depth = depth_row(v)[u];
          if (!(depth >= o.min_depth && depth <= o.max_depth)) continue;
          // ρ along the ray through the voxel is the depth difference times ‖p‖/z ≥ 1, so the depth
          // difference alone settles the voxels behind the band and in front of it without a root.
          const float dz = depth - p.z();
          if (dz <= -tau) continue;
          float along = dz;  // a lower bound of ρ in front of the surface
          if (dz <= tau) {
            along = dz * p.norm() * inv_z;
            if (along <= -tau) continue;
          }
          float sdf = tau;
          bool free_mark = false;
          if (along > tau) {
            // Free space in front of the band: only a voxel held as inside learns anything, and with
            // allocate_free_space one never observed.
            const bool carve = o.carving && voxel->weight > 0.0f && voxel->distance < 0.0f;
            bool mark_free = o.allocate_free_space && voxel->weight <= 0.0f;
            if (mark_free && o.free_space_distance > 0.0f) mark_free = dz * p.norm() * inv_z <= o.free_space_distance;
            if (!carve && !mark_free) continue;
            free_mark = !carve;
          } else {
            const Eigen::Vector3f q(depth * (u - cx) / fx, depth * (v - cy) / fy, depth);
            float normal[3];
            const bool has_normal = plane_model && normals.At(u, v, normal);
            sdf = StoredDistance(p, q, along, has_normal ? normal : nullptr, tau);
          }
          const float c = has_confidence ? frame.confidence.ptr<float>(v)[u] : 1.0f;
          if (!(c >= 0.0f)) continue;  // NaN: the pixel has no confidence
          const WeightInputs in{sdf, tau, mu, depth, c, c};
          const float w = free_mark ? o.free_space_weight : ComputeWeight(o.weighting, in);  // > 0 either way
          if (w <= 0.0f) continue;
          const float intensity = has_intensity ? frame.intensity.ptr<uint8_t>(v)[u] : voxel->intensity;
          if (free_mark) {
            MarkFree(*voxel, o);
          } else {
            if (IsFreeSpaceMark(*voxel)) *voxel = TsdfVoxel{};
            FuseVoxel(*voxel, o.weight_update, o.max_weight, sdf, w, ConfidenceWeight(in), intensity);
          }
          ++updated;
        }
      }
    }
    if (updated > 0) {
      block.updated = true;
      block.holds_inside = false;
      for (const TsdfVoxel& v : block)
        if (v.weight > 0.0f && v.distance < 0.0f) {
          block.holds_inside = true;
          break;
        }
      voxels_updated += updated;
      ++blocks_updated;
    }
  });
  stats.voxels_updated = voxels_updated;
  stats.blocks_updated = blocks_updated;
  return stats;
}

}  // namespace confmap
