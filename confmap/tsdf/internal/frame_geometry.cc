#include "confmap/tsdf/internal/frame_geometry.h"

#include <cmath>

#include "confmap/core/parallel.h"
#include "confmap/tsdf/internal/block_set.h"

namespace confmap::internal {
namespace {

// Which blocks a frame touches is decided on a sparse grid of its rays, one every kRayStride
// pixels each way; the boxes around them are widened to cover the rays in between.
constexpr int kRayStride = 8;

// Calls visit(z, ray) for each sampled pixel with a depth z in [min_depth, max_depth]; ray is
// ((u − cx)/fx, (v − cy)/fy, 1), camera frame.
template <class Visit>
void ForEachSampledRay(const DepthFrame& frame, const TsdfOptions& options, Visit&& visit) {
  const PinholeCamera& cam = frame.camera;
  for (int v = kRayStride / 2; v < cam.height; v += kRayStride) {
    const float* row = frame.depth.ptr<float>(v);
    for (int u = kRayStride / 2; u < cam.width; u += kRayStride) {
      const float z = row[u];
      if (!(z >= options.min_depth && z <= options.max_depth)) continue;
      visit(z, Eigen::Vector3f(static_cast<float>((u - cam.cx) / cam.fx), static_cast<float>((v - cam.cy) / cam.fy), 1.0f));
    }
  }
}

void InsertBox(BlockSet& set, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float inv_block) {
  const Eigen::Vector3i b0 = (lo * inv_block).array().floor().cast<int>();
  const Eigen::Vector3i b1 = (hi * inv_block).array().floor().cast<int>();
  for (int z = b0.z(); z <= b1.z(); ++z)
    for (int y = b0.y(); y <= b1.y(); ++y)
      for (int x = b0.x(); x <= b1.x(); ++x) set.Insert({x, y, z});
}

}  // namespace

std::vector<BlockIndex> BlocksNearSurface(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Each sample's band segment [q − τ, q + τ] is widened by half the gap to the neighbouring
  // sampled rays plus half a voxel diagonal, so no block the band crosses is missed.
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float inv_block = 1.0f / geometry.block_size();
  const float fmin = static_cast<float>(std::min(frame.camera.fx, frame.camera.fy));
  BlockSet set;
  ForEachSampledRay(frame, options, [&](float z, const Eigen::Vector3f& ray) {
    const Eigen::Vector3f dir = R * ray.normalized();
    const Eigen::Vector3f q = R * (ray * z) + t;
    const float margin = 0.71f * kRayStride * z / fmin + 0.87f * geometry.voxel_size();
    const Eigen::Vector3f a = q - options.truncation * dir, b = q + options.truncation * dir;
    InsertBox(set, a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin, inv_block);
  });
  return set.Sorted();
}

std::vector<BlockIndex> BlocksInFreeSpace(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Each ray from its start to q − τ is cut into pieces of half a block, and each piece's box is
  // widened by the gap to the next sampled ray at its far end plus one voxel.
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float inv_block = 1.0f / geometry.block_size();
  const float fmin = static_cast<float>(std::min(frame.camera.fx, frame.camera.fy));
  const float piece = 0.5f * geometry.block_size();
  BlockSet set;
  ForEachSampledRay(frame, options, [&](float z, const Eigen::Vector3f& ray) {
    const float ray_norm = ray.norm();
    const Eigen::Vector3f dir = R * (ray / ray_norm);
    const float range = z * ray_norm;
    const float end = range - options.truncation;
    float s = options.free_space_distance > 0 ? std::max(0.0f, range - options.free_space_distance) : 0.0f;
    for (; s < end; s += piece) {
      const float e = std::min(s + piece, end);
      const Eigen::Vector3f a = t + s * dir, b = t + e * dir;
      const float margin = kRayStride * (e / ray_norm) / fmin + geometry.voxel_size();
      InsertBox(set, a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin, inv_block);
    }
  });
  return set.Sorted();
}

TouchedBlocks AllocateTouchedBlocks(const DepthFrame& frame, TsdfLayer& layer, const TsdfOptions& options) {
  TouchedBlocks out;
  auto allocate = [&](const BlockIndex& index) {
    if (!layer.Find(index)) ++out.allocated;
    return &layer.Allocate(index);
  };
  out.near_indices = BlocksNearSurface(frame, layer.geometry(), options);
  for (const BlockIndex& index : out.near_indices) out.near_surface.push_back(allocate(index));
  if (options.allocate_free_space) {
    out.free_indices = BlocksInFreeSpace(frame, layer.geometry(), options);
    for (const BlockIndex& index : out.free_indices)
      if (!std::binary_search(out.near_indices.begin(), out.near_indices.end(), index))
        out.free_space.push_back(allocate(index));
  }
  return out;
}

DepthTiles::DepthTiles(const cv::Mat& depth, float min_depth, float max_depth)
    : tiles_x_((depth.cols + kTile - 1) / kTile) {
  const int tiles_y = (depth.rows + kTile - 1) / kTile;
  bounds_.resize(2 * static_cast<std::size_t>(tiles_x_) * tiles_y);
  // Each band of kTile rows is reduced down its columns first, element by element so that it runs
  // on vector lanes, then along each tile's kTile columns.
  std::vector<float> column_lo(depth.cols), column_hi(depth.cols);
  for (int ty = 0; ty < tiles_y; ++ty) {
    std::fill(column_lo.begin(), column_lo.end(), INFINITY);
    std::fill(column_hi.begin(), column_hi.end(), -INFINITY);
    for (int v = ty * kTile; v < std::min(depth.rows, (ty + 1) * kTile); ++v) {
      const float* row = depth.ptr<float>(v);
      for (int u = 0; u < depth.cols; ++u) {
        const float d = row[u];
        const bool valid = (d >= min_depth) & (d <= max_depth);  // false for NaN; no branch, for the vector lanes
        const float lo = valid ? d : INFINITY, hi = valid ? d : -INFINITY, a = column_lo[u], b = column_hi[u];
        column_lo[u] = lo < a ? lo : a;
        column_hi[u] = hi > b ? hi : b;
      }
    }
    float* bounds = &bounds_[2 * static_cast<std::size_t>(ty) * tiles_x_];
    for (int tx = 0; tx < tiles_x_; ++tx) {
      float a = INFINITY, b = -INFINITY;
      for (int u = tx * kTile; u < std::min(depth.cols, (tx + 1) * kTile); ++u)
        a = std::min(a, column_lo[u]), b = std::max(b, column_hi[u]);
      bounds[2 * tx] = a, bounds[2 * tx + 1] = b;
    }
  }
  near_.resize(bounds_.size());
  for (int ty = 0; ty < tiles_y; ++ty)
    for (int tx = 0; tx < tiles_x_; ++tx) {
      float a = INFINITY, b = -INFINITY;
      for (int y = std::max(0, ty - 1); y <= std::min(tiles_y - 1, ty + 1); ++y)
        for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) {
          const std::size_t i = 2 * (static_cast<std::size_t>(y) * tiles_x_ + x);
          a = std::min(a, bounds_[i]), b = std::max(b, bounds_[i + 1]);
        }
      const std::size_t i = 2 * (static_cast<std::size_t>(ty) * tiles_x_ + tx);
      near_[i] = a, near_[i + 1] = b;
    }
}

VoxelProjector::VoxelProjector(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options)
    : geometry_(geometry), tiles_(frame.depth, options.min_depth, options.max_depth) {
  const Transform T_cam_world = frame.T_world_cam.inverse();
  R_ = T_cam_world.rotation().cast<float>();
  t_ = T_cam_world.translation().cast<float>();
  const PinholeCamera& cam = frame.camera;
  fx_ = static_cast<float>(cam.fx), fy_ = static_cast<float>(cam.fy);
  cx_ = static_cast<float>(cam.cx), cy_ = static_cast<float>(cam.cy);
  u_max_ = cam.width - 0.5f, v_max_ = cam.height - 0.5f;
  width_ = cam.width, height_ = cam.height;
  half_footprint_ = 0.5f * geometry.voxel_size() * std::max(fx_, fy_);
  min_depth_ = options.min_depth, max_depth_ = options.max_depth;
  truncation_ = options.truncation;
  depth_data_ = frame.depth.data;
  depth_step_ = frame.depth.step;
}

std::size_t MarkFreeSpace(const DepthFrame& frame, const std::vector<TsdfBlock*>& blocks, const GridGeometry& g,
                          const TsdfOptions& o) {
  const VoxelProjector projector(frame, g, o);
  const bool has_confidence = !frame.confidence.empty();
  std::vector<std::size_t> marked(blocks.size(), 0);
  ParallelFor(blocks.size(), o.threads, [&](std::size_t bi) {
    TsdfBlock& block = *blocks[bi];
    std::size_t count = 0;
    projector.ForEachProjectedVoxel(
        block, /*in_front_matters=*/true, [](const TsdfVoxel& voxel) { return voxel.weight > 0.0f; },
        [&](TsdfVoxel& voxel, const Eigen::Vector3f& p, float inv_z, int u, int v, float depth) {
          const float along = (depth - p.z()) * p.norm() * inv_z;
          if (along <= o.truncation || (o.free_space_distance > 0 && along > o.free_space_distance)) return;
          if (has_confidence && !(frame.confidence.ptr<float>(v)[u] >= 0.0f)) return;  // NaN: no confidence
          MarkFree(voxel, o);
          ++count;
        });
    if (count > 0) block.MarkChanged();  // free-space marks never hold inside: the summary stands
    marked[bi] = count;
  });
  std::size_t total = 0;
  for (std::size_t m : marked) total += m;
  return total;
}

}  // namespace confmap::internal
