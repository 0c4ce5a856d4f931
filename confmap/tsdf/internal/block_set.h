// Small open-addressing tables for the per-frame hot paths: the set of block indices a frame
// touches (tens of thousands of mostly repeated inserts), and the map from voxels to the ray-cast
// integrator's point bundles (one look-up each time a row of pixels enters another voxel).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "confmap/core/spatial_hash.h"
#include "confmap/map/index.h"

namespace confmap::internal {

class BlockSet {
 public:
  BlockSet() : slots_(1024, kEmpty) {}

  void Insert(const BlockIndex& b) {
    const uint64_t key = Pack(b);
    if (key == last_) return;
    last_ = key;
    if (2 * (count_ + 1) > slots_.size()) Grow();
    InsertKey(key);
  }

  std::vector<BlockIndex> Sorted() const {
    std::vector<BlockIndex> out;
    out.reserve(count_);
    for (uint64_t key : slots_)
      if (key != kEmpty) out.push_back(Unpack(key));
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  static constexpr int kBits = 21;  // ±1M blocks per axis
  static constexpr int64_t kBias = int64_t{1} << (kBits - 1);
  static uint64_t Pack(const BlockIndex& b) {
    return (uint64_t(b.x + kBias) << (2 * kBits)) | (uint64_t(b.y + kBias) << kBits) | uint64_t(b.z + kBias);
  }
  static BlockIndex Unpack(uint64_t k) {
    const uint64_t mask = (uint64_t{1} << kBits) - 1;
    return {int(int64_t(k >> (2 * kBits)) - kBias), int(int64_t((k >> kBits) & mask) - kBias), int(int64_t(k & mask) - kBias)};
  }
  void InsertKey(uint64_t key) {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = (key * 0x9E3779B97F4A7C15ull) >> 20 & mask;; i = (i + 1) & mask) {
      if (slots_[i] == key) return;
      if (slots_[i] == kEmpty) {
        slots_[i] = key;
        ++count_;
        return;
      }
    }
  }
  void Grow() {
    std::vector<uint64_t> old(slots_.size() * 2, kEmpty);
    old.swap(slots_);
    count_ = 0;
    for (uint64_t key : old)
      if (key != kEmpty) InsertKey(key);
  }

  std::vector<uint64_t> slots_;
  std::size_t count_ = 0;
  uint64_t last_ = kEmpty;
};

// Voxel index → small integer. Keys are compared whole, so any voxel index is exact.
class VoxelIndexMap {
 public:
  explicit VoxelIndexMap(std::size_t expected) {
    std::size_t size = 1024;
    while (size < 2 * expected) size *= 2;
    slots_.resize(size);
  }

  // The value of `key`, inserting `value` first if the key is new; `inserted` says which.
  uint32_t TryEmplace(const GlobalVoxelIndex& key, uint32_t value, bool& inserted) {
    if (2 * (count_ + 1) > slots_.size()) Grow();
    Slot& slot = Find(key);
    inserted = slot.value == kEmpty;
    if (inserted) {
      slot = {key, value};
      ++count_;
    }
    return slot.value;
  }

 private:
  static constexpr uint32_t kEmpty = ~uint32_t{0};
  struct Slot {
    GlobalVoxelIndex key;
    uint32_t value = kEmpty;
  };
  Slot& Find(const GlobalVoxelIndex& key) {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = SpatialHash(key.x, key.y, key.z) & mask;; i = (i + 1) & mask)
      if (slots_[i].value == kEmpty || slots_[i].key == key) return slots_[i];
  }
  void Grow() {
    std::vector<Slot> old(slots_.size() * 2);
    old.swap(slots_);
    for (const Slot& slot : old)
      if (slot.value != kEmpty) Find(slot.key) = slot;
  }

  std::vector<Slot> slots_;
  std::size_t count_ = 0;
};

}  // namespace confmap::internal
