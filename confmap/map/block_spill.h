// Blocks moved out of memory into a scratch file and back, so a map can grow past the memory a
// run may use (Voxblox #262). Owns: the file (removed with the store, and on SIGINT/SIGTERM),
// which blocks it holds and where, and reusing the slots of blocks taken back. A block lives in
// its layer or here, never in both. Not a map file: the bytes are this process's own voxels,
// unversioned and unchecked; io/map_file.h writes maps that are kept.
#pragma once

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/map/layer.h"

namespace confmap {

template <typename VoxelT, typename SummaryT = NoBlockSummary>
class BlockSpill {
  static_assert(std::is_trivially_copyable_v<VoxelT>, "spilled voxels are copied as bytes");

 public:
  using LayerType = Layer<VoxelT, SummaryT>;

  // The file is created at `path` (replacing what is there) on the first eviction.
  explicit BlockSpill(std::string path) : path_(std::move(path)) {}
  ~BlockSpill() {
    if (file_) {
      std::fclose(file_);
      std::remove(path_.c_str());
    }
  }
  BlockSpill(const BlockSpill&) = delete;
  BlockSpill& operator=(const BlockSpill&) = delete;

  const std::string& path() const { return path_; }
  std::size_t size() const { return slots_.size(); }
  bool empty() const { return slots_.empty(); }
  bool Contains(const BlockIndex& index) const { return slots_.count(index) != 0; }
  std::vector<BlockIndex> Indices() const {
    std::vector<BlockIndex> out;
    out.reserve(slots_.size());
    for (const auto& [index, slot] : slots_) out.push_back(index);
    return out;
  }

  // Writes the block to the file and removes it from `layer`. Throws naming the file when the
  // write fails (a full disk), leaving the block in the layer.
  void Evict(LayerType& layer, const BlockIndex& index) {
    const auto* block = layer.Find(index);
    if (!block) return;
    Open();
    const std::size_t bytes = BlockBytes(layer);
    std::size_t slot;
    if (!free_.empty()) {
      slot = free_.back();
      free_.pop_back();
    } else {
      slot = next_slot_++;
    }
    if (fseeko(file_, static_cast<off_t>(slot * bytes), SEEK_SET) != 0 ||
        std::fwrite(block->begin(), 1, bytes, file_) != bytes || std::fflush(file_) != 0) {
      free_.push_back(slot);
      Fail("{}: cannot spill a map block: {}", path_, std::strerror(errno));
    }
    slots_[index] = {slot, block->summary};
    layer.Remove(index);
  }

  // Moves the block back into `layer` (allocated there, its change bits set so that meshers and
  // publishers see it again); false when the block is not here.
  bool Restore(LayerType& layer, const BlockIndex& index) {
    const auto it = slots_.find(index);
    if (it == slots_.end()) return false;
    const std::size_t bytes = BlockBytes(layer);
    auto& block = layer.Allocate(index);
    if (fseeko(file_, static_cast<off_t>(it->second.slot * bytes), SEEK_SET) != 0 ||
        std::fread(block.begin(), 1, bytes, file_) != bytes)
      Fail("{}: cannot read a spilled map block back: {}", path_, std::strerror(errno));
    block.summary = it->second.summary;
    block.MarkChanged();
    free_.push_back(it->second.slot);
    slots_.erase(it);
    return true;
  }

 private:
  static std::size_t BlockBytes(const LayerType& layer) {
    return sizeof(VoxelT) * static_cast<std::size_t>(layer.geometry().voxels_per_block());
  }
  void Open() {
    if (file_) return;
    file_ = std::fopen(path_.c_str(), "w+b");
    if (!file_) Fail("{}: cannot create the spill file for map blocks: {}", path_, std::strerror(errno));
    registration_ = std::make_unique<TemporaryRegistration>(path_);
  }

  std::string path_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<TemporaryRegistration> registration_;
  struct Spilled {
    std::size_t slot;  // voxels at slot × block bytes in the file
    SummaryT summary;  // kept in memory: a few bytes
  };
  std::unordered_map<BlockIndex, Spilled, BlockIndexHash> slots_;
  std::vector<std::size_t> free_;                                      // slots of restored blocks
  std::size_t next_slot_ = 0;
};

}  // namespace confmap
