// Sparse block storage for one kind of voxel. Owns: blocks of voxels_per_side³ voxels in a hash
// map keyed by BlockIndex, allocated on demand, and per-consumer change bits (ChangeConsumer), so
// the ESDF and the incremental mesher each see the blocks changed since they last looked.
// Does not own: what goes into a voxel (integrators) or how it is read out; a layer may attach a
// small per-block summary of its own (SummaryT) that its writers keep and its readers trust.
// Blocks live behind unique_ptr so pointers stay valid while other blocks are allocated.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <new>
#include <unordered_map>
#include <vector>

#include "confmap/map/index.h"

namespace confmap {

// Voxel memory for blocks, carved out of 2 MiB chunks that are offered to the kernel as huge
// pages: a map grows by thousands of 80 KiB blocks, and faulting them in 4 KiB pages at a time
// costs more than the integration that fills them. Released slots are reused.
class BlockArena {
 public:
  explicit BlockArena(std::size_t slot_bytes);
  ~BlockArena();
  BlockArena(const BlockArena&) = delete;
  BlockArena& operator=(const BlockArena&) = delete;

  void* Acquire();
  void Release(void* slot);

 private:
  std::size_t slot_bytes_;
  std::size_t slots_per_chunk_;
  std::vector<void*> chunks_;
  std::vector<void*> free_;
};

// Who consumes a layer's changes (Voxblox's update bits). A writer marks a block changed for all of
// them at once; each consumer takes and clears only its own bit.
enum class ChangeConsumer : std::uint8_t { kEsdf, kMesh };

struct NoBlockSummary {};

template <typename VoxelT, typename SummaryT = NoBlockSummary>
class Block {
 public:
  Block(BlockIndex index, int voxels_per_block, BlockArena& arena)
      : index_(index), count_(voxels_per_block), arena_(arena), voxels_(static_cast<VoxelT*>(arena.Acquire())) {
    std::uninitialized_value_construct_n(voxels_, count_);
  }
  ~Block() {
    std::destroy_n(voxels_, count_);
    arena_.Release(voxels_);
  }
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;

  const BlockIndex& index() const { return index_; }
  VoxelT& voxel(int linear) { return voxels_[linear]; }
  const VoxelT& voxel(int linear) const { return voxels_[linear]; }
  VoxelT* begin() { return voxels_; }
  VoxelT* end() { return voxels_ + count_; }
  const VoxelT* begin() const { return voxels_; }
  const VoxelT* end() const { return voxels_ + count_; }

  // Called by whoever changes the block's voxels (from the thread that owns the block).
  void MarkChanged() { changed_ = kAllConsumers; }
  bool ChangedFor(ChangeConsumer c) const { return changed_ >> static_cast<int>(c) & 1; }
  void ClearChanged(ChangeConsumer c) { changed_ &= static_cast<std::uint8_t>(~(1u << static_cast<int>(c))); }

  SummaryT summary;

 private:
  static constexpr std::uint8_t kAllConsumers = 0xFF;
  std::uint8_t changed_ = 0;
  BlockIndex index_;
  int count_;
  BlockArena& arena_;
  VoxelT* voxels_;
};

template <typename VoxelT, typename SummaryT = NoBlockSummary>
class Layer {
 public:
  using BlockType = Block<VoxelT, SummaryT>;

  explicit Layer(GridGeometry geometry)
      : geometry_(geometry), arena_(std::make_unique<BlockArena>(sizeof(VoxelT) * geometry.voxels_per_block())) {}
  Layer(Layer&&) = default;
  Layer& operator=(Layer&& other) {
    blocks_.clear();  // blocks give their memory back to the arena they came from
    geometry_ = other.geometry_;
    arena_ = std::move(other.arena_);
    blocks_ = std::move(other.blocks_);
    return *this;
  }
  ~Layer() { blocks_.clear(); }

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
    if (!slot) slot = std::make_unique<BlockType>(index, geometry_.voxels_per_block(), *arena_);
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

  // Calls visit(block) for every block in the table's own order: for work whose result does not
  // depend on the order, where SortedIndices' sort and look-ups would cost more than the work.
  template <class Visit>
  void ForEachBlockUnordered(Visit&& visit) {
    for (auto& [index, block] : blocks_) visit(*block);
  }

  // All block indices in a fixed (sorted) order, so parallel loops and outputs are reproducible.
  std::vector<BlockIndex> SortedIndices() const {
    std::vector<BlockIndex> out;
    out.reserve(blocks_.size());
    for (const auto& [index, block] : blocks_) out.push_back(index);
    std::sort(out.begin(), out.end());
    return out;
  }

  // The blocks changed for `consumer` since its last call, sorted; clears its bit on them (other
  // consumers' bits stay). Blocks removed meanwhile are not reported.
  std::vector<BlockIndex> TakeChanged(ChangeConsumer consumer) {
    std::vector<BlockIndex> out;
    for (auto& [index, block] : blocks_)
      if (block->ChangedFor(consumer)) {
        block->ClearChanged(consumer);
        out.push_back(index);
      }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  GridGeometry geometry_;
  std::unique_ptr<BlockArena> arena_;  // declared before blocks_: outlives them
  std::unordered_map<BlockIndex, std::unique_ptr<BlockType>, BlockIndexHash> blocks_;
};

}  // namespace confmap
