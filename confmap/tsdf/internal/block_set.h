// A small open-addressing set of block indices: the hot path of deciding which blocks a frame
// touches inserts tens of thousands of mostly repeated indices per frame.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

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

}  // namespace confmap::internal
