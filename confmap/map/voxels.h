// What a voxel holds, per layer. Plain structs; sizes are part of the documented memory cost.
#pragma once

#include <cstdint>

namespace confmap {

// 20 bytes: with 16³ voxels a block costs 80 KiB.
struct TsdfVoxel {
  float distance = 0.0f;    // Φ, metres, truncated to ±τ
  float weight = 0.0f;      // Ω, fusion weight; 0 = never observed
  float confidence = 0.0f;  // reported confidence: own average under `decoupled`, else = weight
  // The spread of the signed distances fused into Φ: their weighted variance (m²) under the same
  // recursion as Φ (exact under accumulate and decoupled; as recency-weighted as Φ under average).
  // NaN = unknown (a voxel loaded from a map file of format 1).
  float distance_variance = 0.0f;
  uint16_t observations = 0;  // frames that fused a distance here, up to 65535; 0 with Ω > 0 = unknown
  uint8_t intensity = 0;    // fused image intensity (grey), 0..255
  // Observed only as free space so far (tsdf's MarkFree): a flag, not a sentinel weight, so a mark
  // stays a mark when free_space_weight changes between runs.
  bool free_space = false;
};
static_assert(sizeof(TsdfVoxel) == 20, "TsdfVoxel layout is documented as 20 bytes");

}  // namespace confmap
