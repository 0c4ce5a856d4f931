// Sparse block storage for one kind of voxel. Owns: blocks of voxels_per_side³ voxels in a hash
// map keyed by BlockIndex, allocated on demand; per-block "updated" flags for incremental
// consumers (mesh, ESDF). Does not own: what goes into a voxel (integrators) or how it is read out.
// Blocks live behind unique_ptr so pointers stay valid while other blocks are allocated.
#pragma once

#include <algorithm>
#include <memory>
#include <unordered_map>
#include <vector>

#include "confmap/map/index.h"

namespace confmap {

template <typename VoxelT>
class Block {
 public:
  Block(BlockIndex index, int voxels_per_block) : index_(index), voxels_(voxels_per_block) {}

  const BlockIndex& index() const { return index_; }
  VoxelT& voxel(int linear) { return voxels_[linear]; }
  const VoxelT& voxel(int linear) const { return voxels_[linear]; }
  std::vector<VoxelT>& voxels() { return voxels_; }
  const std::vector<VoxelT>& voxels() const { return voxels_; }

  bool updated = false;  // set by integrators, cleared by whoever consumes the change

 private:
  BlockIndex index_;
  std::vector<VoxelT> voxels_;
};

template <typename VoxelT>
class Layer {
 public:
  using BlockType = Block<VoxelT>;

  explicit Layer(GridGeometry geometry) : geometry_(geometry) {}

  const GridGeometry& geometry() const { return geometry_; }
  std::size_t size() const { return blocks_.size(); }
  static constexpr std::size_t BytesPerVoxel() { return sizeof(VoxelT); }

  BlockType* Find(const BlockIndex& index) {
    auto it = blocks_.find(index);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  const BlockType* Find(const BlockIndex& index) const {
    auto it = blocks_.find(index);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  // Not thread-safe: allocate on one thread, then update blocks in parallel.
  BlockType& Allocate(const BlockIndex& index) {
    auto& slot = blocks_[index];
    if (!slot) slot = std::make_unique<BlockType>(index, geometry_.voxels_per_block());
    return *slot;
  }
  void Remove(const BlockIndex& index) { blocks_.erase(index); }

  const VoxelT* FindVoxel(const GlobalVoxelIndex& v) const {
    const BlockType* block = Find(geometry_.BlockOf(v));
    return block ? &block->voxel(geometry_.LinearIndex(geometry_.LocalOf(v))) : nullptr;
  }
  VoxelT* FindVoxel(const GlobalVoxelIndex& v) {
    BlockType* block = Find(geometry_.BlockOf(v));
    return block ? &block->voxel(geometry_.LinearIndex(geometry_.LocalOf(v))) : nullptr;
  }

  // All block indices in a fixed (sorted) order, so parallel loops and outputs are reproducible.
  std::vector<BlockIndex> SortedIndices() const {
    std::vector<BlockIndex> out;
    out.reserve(blocks_.size());
    for (const auto& [index, block] : blocks_) out.push_back(index);
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  GridGeometry geometry_;
  std::unordered_map<BlockIndex, std::unique_ptr<BlockType>, BlockIndexHash> blocks_;
};

}  // namespace confmap
