// What one depth frame touches, shared by both integrators: the blocks near its surfaces and in the
// free space in front of them, the stored distance of a voxel, and the walk over a block's voxels
// projected into the image. Internal to the tsdf stage.
#pragma once

#include <algorithm>
#include <cstdint>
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
  v.distance = o.TruncationDistance();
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
  // The farthest view over the same pixels: their greatest depth, infinite if one has no valid depth.
  float NeighbourhoodFarthest(int tile) const { return near_far_[tile]; }
  int tiles_x() const { return tiles_x_; }
  const float* bounds() const { return bounds_.data(); }

 private:
  int tiles_x_;
  std::vector<float> bounds_;  // lo, hi of each tile, side by side: one cache line per look-up
  std::vector<float> near_;    // the same over each tile's 3 × 3 neighbourhood
  std::vector<float> near_far_;  // NeighbourhoodFarthest of each tile
};

// Projects the voxel centres of a block into the frame's depth image (nearest pixel).
class VoxelProjector {
 public:
  VoxelProjector(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options);

  // Calls visit(voxel, p, inv_z, u, v, depth) for each voxel of `block` that `skip(voxel)` does not
  // rule out, whose centre p (camera frame, inv_z = 1/p.z) lies in front of the camera and lands
  // on pixel (u, v) — or within half its footprint of the image, (u, v) then the nearest pixel —
  // with a depth in [min_depth, max_depth]. A voxel more than τ behind its pixel's depth is left
  // out, and so is one more than τ in front of it unless `in_front_matters` (carving, free-space
  // marks): neither could change. Each voxel is visited at most once, brick by brick.
  template <class Skip, class Visit>
  void ForEachProjectedVoxel(TsdfBlock& block, bool in_front_matters, Skip&& skip, Visit&& visit) const {
    const int n = geometry_.voxels_per_side();
    const float mu = geometry_.voxel_size();
    const Eigen::Vector3f origin = geometry_.BlockOrigin(block.index());
    const Eigen::Matrix3f steps = R_ * mu;  // camera-frame step of one voxel along each block axis
    // Without carving or free-space marks a voxel more than τ in front of every depth of its
    // pixel's tile cannot change either.
    const float front_limit = in_front_matters ? INFINITY : truncation_;
    // The block is walked in bricks of kSide³ voxels: one look at a brick's corners and the
    // depth tiles under it rules out most bricks (outside the image, wholly behind or in front of
    // the band) before any of its voxels is projected. Three in four bricks fail that look, so
    // groups of 2³ bricks take it first and a failed group rules out its eight bricks at once.
    ProjectedBrick brick;
    constexpr int kSide = ProjectedBrick::kSide, kGroup = 2 * kSide;
    auto corner = [&](int x, int y, int z) {
      return Eigen::Vector3f(R_ * (origin + (Eigen::Vector3f(x, y, z) + Eigen::Vector3f::Constant(0.5f)) * mu) + t_);
    };
    for (int gz = 0; gz < n; gz += kGroup)
      for (int gy = 0; gy < n; gy += kGroup)
        for (int gx = 0; gx < n; gx += kGroup) {
          const Eigen::Vector3i group(std::min(kGroup, n - gx), std::min(kGroup, n - gy), std::min(kGroup, n - gz));
          if (!BrickMayMatter(corner(gx, gy, gz), steps, group, front_limit)) continue;
          for (int bz = gz; bz < gz + group.z(); bz += kSide)
            for (int by = gy; by < gy + group.y(); by += kSide)
              for (int bx = gx; bx < gx + group.x(); bx += kSide) {
                const Eigen::Vector3i extent(std::min(kSide, n - bx), std::min(kSide, n - by), std::min(kSide, n - bz));
                const Eigen::Vector3f first = corner(bx, by, bz);
                std::uint64_t candidates = ProjectBrick(first, steps, extent, front_limit, brick);
                while (candidates) {
                  const int i = __builtin_ctzll(candidates);
                  candidates &= candidates - 1;
                  const int x = i % kSide, y = i / kSide % kSide, z = i / (kSide * kSide);
                  TsdfVoxel& voxel = block.voxel((bx + x) + n * ((by + y) + n * (bz + z)));
                  if (skip(voxel)) continue;
                  const int u = brick.u[i], v = brick.v[i];
                  const float depth = reinterpret_cast<const float*>(depth_data_ + v * depth_step_)[u];
                  if (!(depth >= min_depth_ && depth <= max_depth_)) continue;
                  const Eigen::Vector3f p = first + steps * Eigen::Vector3f(x, y, z);
                  visit(voxel, p, brick.inv_z[i], u, v, depth);
                }
              }
        }
  }

  const DepthTiles& tiles() const { return tiles_; }
  const Eigen::Matrix3f& R_cam_world() const { return R_; }
  float fx() const { return fx_; }
  float fy() const { return fy_; }
  float cx() const { return cx_; }
  float cy() const { return cy_; }

 private:
  // The voxels of one brick, projected: the nearest pixel (u, v) and 1/z of each, x fastest.
  struct ProjectedBrick {
    static constexpr int kSide = 4;
    static constexpr int kVoxels = kSide * kSide * kSide;
    static_assert(kVoxels <= 64, "the candidates of a brick are the bits of one word");
    float inv_z[kVoxels];
    int u[kVoxels], v[kVoxels];
  };
  // The candidates among the extent.x × extent.y × extent.z voxels of the brick whose first voxel
  // centre is `first` (camera frame, `steps` the step along each block axis), one bit each: in
  // front of the camera, the footprint reaching into the image, and the pixel's depth tile holding
  // a depth that puts the voxel within τ behind and `front_limit` in front of it. The brick as a
  // whole is tested first, from its corners; `out` holds the projections of the candidates.
  std::uint64_t ProjectBrick(const Eigen::Vector3f& first, const Eigen::Matrix3f& steps, const Eigen::Vector3i& extent,
                             float front_limit, ProjectedBrick& out) const;
  // Whether any voxel centre of a brick may be a candidate: the box of those centres, projected
  // from its corners, against the image and the depth tiles it covers.
  bool BrickMayMatter(const Eigen::Vector3f& first, const Eigen::Matrix3f& steps, const Eigen::Vector3i& extent,
                      float front_limit) const;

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
