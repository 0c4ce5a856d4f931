#include "confmap/map/layer.h"

#include <sys/mman.h>

#include <cstdlib>

namespace confmap {
namespace {
constexpr std::size_t kChunkBytes = std::size_t{2} << 20;  // one x86-64 huge page
}  // namespace

BlockArena::BlockArena(std::size_t slot_bytes)
    : slot_bytes_((slot_bytes + 63) / 64 * 64), slots_per_chunk_(std::max<std::size_t>(1, kChunkBytes / slot_bytes_)) {}

BlockArena::~BlockArena() {
  for (void* chunk : chunks_) std::free(chunk);
}

void* BlockArena::Acquire() {
  if (free_.empty()) {
    const std::size_t bytes = std::max(kChunkBytes, slot_bytes_);
    void* chunk = std::aligned_alloc(kChunkBytes, (bytes + kChunkBytes - 1) / kChunkBytes * kChunkBytes);
    if (!chunk) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(chunk, bytes, MADV_HUGEPAGE);  // a hint; without transparent huge pages nothing changes
#endif
    chunks_.push_back(chunk);
    for (std::size_t i = slots_per_chunk_; i-- > 0;) free_.push_back(static_cast<char*>(chunk) + i * slot_bytes_);
  }
  void* slot = free_.back();
  free_.pop_back();
  return slot;
}

void BlockArena::Release(void* slot) { free_.push_back(slot); }

}  // namespace confmap
