// Integer indices of the voxel grid and the math between world points, blocks and voxels.
// Owns: the typed index structs and GridGeometry (voxel size, voxels per block side), exact at
// negative coordinates and block borders (floor division, never truncation).
// Does not own: storage (layer.h) or what a voxel holds (voxels.h).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "confmap/core/spatial_hash.h"

namespace confmap {

// Index of a block in the block grid.
struct BlockIndex {
  int x = 0, y = 0, z = 0;
  friend bool operator==(const BlockIndex& a, const BlockIndex& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
  friend bool operator!=(const BlockIndex& a, const BlockIndex& b) { return !(a == b); }
  friend bool operator<(const BlockIndex& a, const BlockIndex& b) {
    return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z < b.z;
  }
};

// Index of a voxel inside its block, each component in [0, voxels_per_side).
struct VoxelIndex {
  int x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelIndex& a, const VoxelIndex& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
};

// Index of a voxel in the whole (unbounded) voxel grid.
struct GlobalVoxelIndex {
  int64_t x = 0, y = 0, z = 0;
  friend bool operator==(const GlobalVoxelIndex& a, const GlobalVoxelIndex& b) {
    return a.x == b.x && a.y == b.y && a.z == b.z;
  }
};

struct BlockIndexHash {
  std::size_t operator()(const BlockIndex& b) const {
    return SpatialHash(b.x, b.y, b.z);
  }
};

struct GlobalVoxelIndexHash {
  std::size_t operator()(const GlobalVoxelIndex& v) const { return SpatialHash(v.x, v.y, v.z); }
};

inline int64_t FloorDiv(int64_t a, int64_t b) {
  const int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

// A map's voxel indices stay within ±2¹⁹ per axis (the mesher's edge keys and the block sets
// assume it; the map file refuses blocks beyond): ±26 km of a map origin at 5 cm voxels.
inline constexpr int64_t kMaxVoxelIndex = int64_t{1} << 19;

class GridGeometry {
 public:
  GridGeometry(float voxel_size, int voxels_per_side)
      : voxel_size_(voxel_size), voxels_per_side_(voxels_per_side), block_size_(voxel_size * voxels_per_side) {
    for (int k = 0; k < 31; ++k)
      if ((1 << k) == voxels_per_side) shift_ = k;
  }

  float voxel_size() const { return voxel_size_; }
  int voxels_per_side() const { return voxels_per_side_; }
  float block_size() const { return block_size_; }
  int voxels_per_block() const { return voxels_per_side_ * voxels_per_side_ * voxels_per_side_; }
  // Blocks b with |b| < MaxBlockIndex() on every axis (and b = −MaxBlockIndex()) are in range.
  int64_t MaxBlockIndex() const { return kMaxVoxelIndex / voxels_per_side_; }
  bool InRange(const BlockIndex& b) const {
    const int64_t limit = MaxBlockIndex();
    for (int64_t c : {b.x, b.y, b.z})
      if (c >= limit || c < -limit) return false;
    return true;
  }
  // How far from the map's (0, 0, 0) its blocks reach on each axis, metres.
  double Reach() const { return double(MaxBlockIndex()) * block_size_; }

  // Voxel v covers [v·μ, (v+1)·μ) on each axis; its centre is (v + ½)·μ.
  GlobalVoxelIndex VoxelOf(const Eigen::Vector3f& p) const {
    return {static_cast<int64_t>(std::floor(p.x() / voxel_size_)), static_cast<int64_t>(std::floor(p.y() / voxel_size_)),
            static_cast<int64_t>(std::floor(p.z() / voxel_size_))};
  }
  BlockIndex BlockOf(const Eigen::Vector3f& p) const {
    return {static_cast<int>(std::floor(p.x() / block_size_)), static_cast<int>(std::floor(p.y() / block_size_)),
            static_cast<int>(std::floor(p.z() / block_size_))};
  }
  // Ray casts call these per voxel: a power-of-two block side (the default 16) takes shifts and
  // masks, which floor like FloorDiv, instead of 64-bit divisions.
  BlockIndex BlockOf(const GlobalVoxelIndex& v) const {
    if (shift_ >= 0) return {static_cast<int>(v.x >> shift_), static_cast<int>(v.y >> shift_), static_cast<int>(v.z >> shift_)};
    return {static_cast<int>(FloorDiv(v.x, voxels_per_side_)), static_cast<int>(FloorDiv(v.y, voxels_per_side_)),
            static_cast<int>(FloorDiv(v.z, voxels_per_side_))};
  }
  VoxelIndex LocalOf(const GlobalVoxelIndex& v) const {
    if (shift_ >= 0) {
      const int64_t mask = voxels_per_side_ - 1;
      return {static_cast<int>(v.x & mask), static_cast<int>(v.y & mask), static_cast<int>(v.z & mask)};
    }
    const int64_t n = voxels_per_side_;
    return {static_cast<int>(v.x - FloorDiv(v.x, n) * n), static_cast<int>(v.y - FloorDiv(v.y, n) * n),
            static_cast<int>(v.z - FloorDiv(v.z, n) * n)};
  }
  GlobalVoxelIndex GlobalOf(const BlockIndex& b, const VoxelIndex& v) const {
    const int64_t n = voxels_per_side_;
    return {b.x * n + v.x, b.y * n + v.y, b.z * n + v.z};
  }
  Eigen::Vector3f VoxelCenter(const GlobalVoxelIndex& v) const {
    return {(v.x + 0.5f) * voxel_size_, (v.y + 0.5f) * voxel_size_, (v.z + 0.5f) * voxel_size_};
  }
  Eigen::Vector3f BlockOrigin(const BlockIndex& b) const {
    return {b.x * block_size_, b.y * block_size_, b.z * block_size_};
  }
  // Linear offset of a voxel inside its block's array (x fastest).
  int LinearIndex(const VoxelIndex& v) const { return v.x + voxels_per_side_ * (v.y + voxels_per_side_ * v.z); }
  VoxelIndex FromLinear(int i) const {
    return {i % voxels_per_side_, (i / voxels_per_side_) % voxels_per_side_, i / (voxels_per_side_ * voxels_per_side_)};
  }

 private:
  float voxel_size_;
  int voxels_per_side_;
  float block_size_;
  int shift_ = -1;  // log2(voxels_per_side) when a power of two
};

}  // namespace confmap
