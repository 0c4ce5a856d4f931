// The TSDF layer: blocks of TsdfVoxel. Its own header so that consumers of the map (meshing, the
// ESDF, writers) see the storage without the integrators.
#pragma once

#include "confmap/map/layer.h"
#include "confmap/map/voxels.h"

namespace confmap {

// Kept by the integrators for every block they change; read by them and by the ESDF.
struct TsdfBlockSummary {
  // Whether some observed voxel has Φ < 0. Only such blocks have anything for carving to revise
  // and only near them can a zero crossing lie, so the others are skipped away from the surface.
  bool holds_inside = false;
};

using TsdfLayer = Layer<TsdfVoxel, TsdfBlockSummary>;
using TsdfBlock = TsdfLayer::BlockType;

// Recomputes `block.summary` after its voxels changed and marks it changed for every consumer.
inline void FinishBlockUpdate(TsdfBlock& block) {
  block.MarkChanged();
  block.summary.holds_inside = false;
  for (const TsdfVoxel& v : block)
    if (v.weight > 0.0f && v.distance < 0.0f) {
      block.summary.holds_inside = true;
      return;
    }
}

// The same, for a caller that knows whether a voxel it changed now holds Φ < 0 (`gained_inside`):
// then the block holds inside, and one that held none before and gained none still holds none,
// both without a scan. Only a block that held inside and gained none is scanned.
inline void FinishBlockUpdate(TsdfBlock& block, bool gained_inside) {
  if (gained_inside || !block.summary.holds_inside) {
    block.MarkChanged();
    block.summary.holds_inside = gained_inside;
    return;
  }
  FinishBlockUpdate(block);
}

}  // namespace confmap
