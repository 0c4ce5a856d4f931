// The Euclidean signed distance field a planner reads. Owns: what an ESDF voxel holds and the
// layer type (same block geometry as the TSDF it is built from, one ESDF block per TSDF block).
// Does not own: how distances are computed (esdf_integrator.h) or read at arbitrary points
// (esdf_query.h).
#pragma once

#include <cstdint>

#include "confmap/map/layer.h"

namespace confmap {

// 8 bytes: with 16³ voxels an ESDF block costs 32 KiB, half a TSDF block.
struct EsdfVoxel {
  // Metres to the nearest observed surface: negative inside where the TSDF says inside, ±max_distance
  // where no surface lies within max_distance. Meaningless unless kObserved.
  float distance = 0.0f;
  // Offset in voxels from this voxel to the surface voxel its distance comes from ("site"); the
  // distance's own voxel (0, 0, 0) for surface voxels. Valid when kHasSite.
  int8_t site[3] = {0, 0, 0};
  uint8_t flags = 0;

  static constexpr uint8_t kObserved = 1;  // the TSDF voxel has weight ≥ min_weight
  static constexpr uint8_t kSurface = 2;   // fixed: distance taken from the TSDF (near a zero crossing)
  static constexpr uint8_t kHasSite = 4;   // distance comes from a surface voxel within max_distance
  static constexpr uint8_t kInside = 8;    // the TSDF distance is negative
  static constexpr uint8_t kQueued = 16;   // transient, inside one update

  bool observed() const { return flags & kObserved; }
  bool surface() const { return flags & kSurface; }
  bool has_site() const { return flags & kHasSite; }
  bool inside() const { return flags & kInside; }
};
static_assert(sizeof(EsdfVoxel) == 8, "EsdfVoxel layout is documented as 8 bytes");

using EsdfLayer = Layer<EsdfVoxel>;

}  // namespace confmap
