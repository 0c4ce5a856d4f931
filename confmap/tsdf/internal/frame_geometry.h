// What one depth frame touches, shared by both integrators: the blocks near its surfaces and in the
// free space in front of them, the stored distance of a voxel, and the walk over a block's voxels
// projected into the image. Internal to the tsdf stage.
#pragma once

#include <algorithm>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap::internal {

// The stored signed distance of a voxel at p (camera or world frame, like q and normal) for the
// measured point q that lies `along_ray` metres beyond it on the viewing ray: that ray distance
// under kRay or where the normal is missing, the distance to the tangent plane at q under kPlane.
// Either way the band is |along_ray| ≤ τ, so the plane is only trusted within τ of q, where a
// curved surface's tangent plane still fits it.
inline float StoredDistance(const Eigen::Vector3f& p, const Eigen::Vector3f& q, float along_ray, const float* normal,
                            float truncation) {
  if (!normal || (normal[0] == 0.0f && normal[1] == 0.0f && normal[2] == 0.0f)) return along_ray;
  const float d = normal[0] * (p.x() - q.x()) + normal[1] * (p.y() - q.y()) + normal[2] * (p.z() - q.z());
  return std::clamp(d, -truncation, truncation);
}

// A never-observed voxel seen through becomes observed free space (see free_space_weight).
inline void MarkFree(TsdfVoxel& v, const TsdfOptions& o) {
  v.distance = o.truncation;
  v.weight = o.free_space_weight;
  v.confidence = 0.0f;
  v.free_space = true;
}

// Blocks within τ along the viewing ray of the frame's measured surface points. Sorted.
std::vector<BlockIndex> BlocksNearSurface(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options);

// Blocks that the viewing rays cross between the camera (or free_space_distance in front of the
// measured point) and the start of the band at q − τ: what allocate_free_space adds. Sorted.
std::vector<BlockIndex> BlocksInFreeSpace(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options);

// The blocks a frame touches, allocated: those near its surfaces, and with allocate_free_space
// the other blocks its rays cross in front of the band. Each list is sorted.
struct TouchedBlocks {
  std::vector<TsdfBlock*> near_surface;
  std::vector<TsdfBlock*> free_space;
  std::vector<BlockIndex> near_indices, free_indices;  // free_indices: every block in free space, near ones too
  std::size_t allocated = 0;                            // blocks new to the layer
};
TouchedBlocks AllocateTouchedBlocks(const DepthFrame& frame, TsdfLayer& layer, const TsdfOptions& options);

// The least and greatest valid depth of each kTile × kTile pixel tile of a depth image: bounds
// small enough to stay in cache, that settle most voxels before the depth image is read.
class DepthTiles {
 public:
  static constexpr int kTile = 8;
  DepthTiles(const cv::Mat& depth, float min_depth, float max_depth);

  // The tile holding pixel (u, v), both ≥ 0.
  int TileOf(int u, int v) const { return (v / kTile) * tiles_x_ + u / kTile; }
  // The least and greatest valid depth of a tile; lo > hi when none is valid.
  void Bounds(int tile, float& lo, float& hi) const { lo = bounds_[2 * tile], hi = bounds_[2 * tile + 1]; }
  // The same over the tile and its eight neighbours: every pixel within kTile of the tile's own.
  void NeighbourhoodBounds(int tile, float& lo, float& hi) const { lo = near_[2 * tile], hi = near_[2 * tile + 1]; }

 private:
  int tiles_x_;
  std::vector<float> bounds_;  // lo, hi of each tile, side by side: one cache line per look-up
  std::vector<float> near_;    // the same over each tile's 3 × 3 neighbourhood
};

// Projects the voxel centres of a block into the frame's depth image (nearest pixel).
class VoxelProjector {
 public:
  VoxelProjector(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options);

  // Calls visit(voxel, p, inv_z, u, v, depth) for each voxel of `block` that `skip(voxel)` does not
  // rule out, whose centre p (camera frame, inv_z = 1/p.z) lies in front of the camera and lands
  // on pixel (u, v) — or within half its footprint of the image, (u, v) then the nearest pixel —
  // with a depth in [min_depth, max_depth]. Voxels are visited in storage order. A voxel more than
  // τ behind its pixel's depth is left out, and so is one more than τ in front of it unless
  // `in_front_matters` (carving, free-space marks): neither could change.
  template <class Skip, class Visit>
  void ForEachProjectedVoxel(TsdfBlock& block, bool in_front_matters, Skip&& skip, Visit&& visit) const {
    const int n = geometry_.voxels_per_side();
    const float mu = geometry_.voxel_size();
    const Eigen::Vector3f origin = geometry_.BlockOrigin(block.index());
    const Eigen::Vector3f dx = R_.col(0) * mu;
    // Without carving or free-space marks a voxel more than τ in front of every depth of its
    // pixel's tile cannot change either.
    const float front_limit = in_front_matters ? INFINITY : truncation_;
    const float u_clamp = static_cast<float>(width_ - 1), v_clamp = static_cast<float>(height_ - 1);
    // A row is walked in chunks: first the projection of every voxel of the chunk, branch-free so
    // that it runs on vector lanes, then the voxels that land in the image, one by one.
    constexpr int kChunk = 16;
    float z_of[kChunk], inv_z_of[kChunk];
    int u_of[kChunk], v_of[kChunk], tile_of[kChunk], in_image[kChunk];
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y) {
        const Eigen::Vector3f row_start = R_ * (origin + Eigen::Vector3f(0.5f * mu, (y + 0.5f) * mu, (z + 0.5f) * mu)) + t_;
        TsdfVoxel* row = &block.voxel(n * (y + n * z));
        for (int x0 = 0; x0 < n; x0 += kChunk) {
          const int m = std::min(kChunk, n - x0);
          for (int i = 0; i < m; ++i) {
            const float xf = static_cast<float>(x0 + i);
            const float px = row_start.x() + dx.x() * xf, py = row_start.y() + dx.y() * xf, pz = row_start.z() + dx.z() * xf;
            const float inv_z = 1.0f / pz;  // used only where pz > 1e-3 (a plain division keeps the loop on vector lanes)
            const float uf = fx_ * px * inv_z + cx_, vf = fy_ * py * inv_z + cy_;
            // A voxel whose footprint reaches into the image takes the nearest border pixel: else a
            // surface seen only at the image's edge (the floor below a tilted camera, the whole lap
            // long) never gets the voxels on both sides of it and stays unmeshed.
            const float reach = half_footprint_ * inv_z;
            in_image[i] = (pz > 1e-3f) & (uf >= -0.5f - reach) & (vf >= -0.5f - reach) & (uf < u_max_ + reach) &
                          (vf < v_max_ + reach);
            z_of[i] = pz, inv_z_of[i] = inv_z;
            u_of[i] = static_cast<int>(std::min(u_clamp, std::max(0.0f, uf + 0.5f)));  // NaN → 0
            v_of[i] = static_cast<int>(std::min(v_clamp, std::max(0.0f, vf + 0.5f)));
            tile_of[i] = tiles_.TileOf(u_of[i], v_of[i]);
          }
          for (int i = 0; i < m; ++i) {
            if (!in_image[i] || skip(row[x0 + i])) continue;
            const int u = u_of[i], v = v_of[i];
            // The tile's depth bounds (small enough to stay in cache) settle most voxels before the
            // depth image is read: behind the band of every pixel of the tile, or in front of it.
            float lo, hi;
            tiles_.Bounds(tile_of[i], lo, hi);
            if (!(hi - z_of[i] > -truncation_ && lo - z_of[i] <= front_limit)) continue;
            const float depth = reinterpret_cast<const float*>(depth_data_ + v * depth_step_)[u];
            if (!(depth >= min_depth_ && depth <= max_depth_)) continue;
            const Eigen::Vector3f p = row_start + dx * static_cast<float>(x0 + i);
            visit(row[x0 + i], p, inv_z_of[i], u, v, depth);
          }
        }
      }
  }

  const DepthTiles& tiles() const { return tiles_; }
  const Eigen::Matrix3f& R_cam_world() const { return R_; }
  const Eigen::Vector3f& t_cam_world() const { return t_; }
  float fx() const { return fx_; }
  float fy() const { return fy_; }
  float cx() const { return cx_; }
  float cy() const { return cy_; }

 private:
  GridGeometry geometry_;
  Eigen::Matrix3f R_;
  Eigen::Vector3f t_;
  float fx_, fy_, cx_, cy_, u_max_, v_max_, min_depth_, max_depth_, truncation_;
  float half_footprint_;  // half a voxel's width in pixels at 1 m
  int width_, height_;
  const uchar* depth_data_;
  std::size_t depth_step_;
  DepthTiles tiles_;
};

// Marks the never-observed voxels of `blocks` that the frame sees more than τ in front of the
// measured surface (within free_space_distance of it, when set) as observed free space: Φ = +τ
// with free_space_weight and confidence 0. Marks the blocks it changes as changed.
// Returns the number of voxels marked.
std::size_t MarkFreeSpace(const DepthFrame& frame, const std::vector<TsdfBlock*>& blocks, const GridGeometry& geometry,
                          const TsdfOptions& options);

}  // namespace confmap::internal
