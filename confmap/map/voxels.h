// What a voxel holds, per layer. Plain structs; sizes are part of the documented memory cost.
#pragma once

#include <cstdint>

namespace confmap {

// 16 bytes (14 used + padding): with 16³ voxels a block costs 64 KiB.
struct TsdfVoxel {
  float distance = 0.0f;    // Φ, metres, truncated to ±τ
  float weight = 0.0f;      // Ω, fusion weight; 0 = never observed
  float confidence = 0.0f;  // reported confidence: own average under `decoupled`, else = weight
  uint8_t intensity = 0;    // fused image intensity (grey), 0..255
  // Observed only as free space so far (tsdf's MarkFree): a flag, not a sentinel weight, so a mark
  // stays a mark when free_space_weight changes between runs.
  bool free_space = false;
};
static_assert(sizeof(TsdfVoxel) == 16, "TsdfVoxel layout is documented as 16 bytes");

}  // namespace confmap
