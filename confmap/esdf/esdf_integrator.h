// Builds and incrementally maintains an EsdfLayer from a TsdfLayer. Owns: which voxels are the
// surface (fixed band), the raise/lower wavefronts that carry distances outward to max_distance,
// the two distance variants and the bookkeeping of what changed since the last update.
// Does not own: the TSDF or its free-space allocation (tsdf/), point queries (esdf_query.h),
// pictures or files (viz/, io/).
//
// Surface voxels: observed TSDF voxels with an observed 26-neighbour of the other sign (a zero
// crossing, as the mesher sees it) whose distance, min(|Φ|, the crossing interpolated towards an
// opposite axis neighbour), is below fixed_band·μ; they keep that distance. Every
// other observed voxel takes the distance of a surface voxel of its own sign through a wavefront
// (Dial's bucketed queue) over the observed voxels of that sign; unobserved voxels stay unknown.
//   quasi_euclidean (Voxblox): the length of the shortest 26-neighbour path (steps μ, √2μ, √3μ)
//     to a surface voxel plus its Φ; overestimates the Euclidean distance by at most 8.3 %
//     (the chamfer ratio √(4 − 2√2) of the (2,1,0)-like directions) plus the band's error.
//   site (FIESTA / voxfield): every voxel carries its surface voxel ("site") and its distance is
//     |v − site|·μ + Φ(site), so the wave only decides which site wins, never adds up steps. Not
//     the exact Euclidean distance: an upper bound of it (the surface lies within Φ(site) of the
//     site), within a voxel of the analytic distance on the test scenes.
// Incremental updates start from the TSDF blocks changed for ChangeConsumer::kEsdf: surface
// voxels that vanish, move away or change sign invalidate every voxel whose distance came from them
// (raise), which is then refilled from its valid neighbours and the new surface (lower).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/esdf/esdf_layer.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

enum class EsdfVariant {
  kQuasiEuclidean,  // Voxblox: 26-neighbour path lengths
  kSite,            // nearest surface voxel carried along (FIESTA, voxfield)
};
template <>
struct EnumNames<EsdfVariant> {
  static const std::vector<std::pair<EsdfVariant, std::string>>& Get();
};

struct EsdfOptions {
  bool enabled = false;        // pipelines: build the ESDF (and allocate free space in the TSDF for it)
  EsdfVariant variant = EsdfVariant::kSite;
  float max_distance = 2.0f;   // metres; farther observed voxels hold ±max_distance (at most 127 voxels)
  float min_weight = 1e-4f;    // TSDF voxels below this weight are unobserved (as for the mesh)
  float fixed_band = 1.0f;     // voxels; surface voxels lie closer than this to their zero crossing
  float min_change = 1e-3f;    // metres; smaller changes of a surface voxel's Φ start no waves (Voxblox min_diff)
  int threads = 0;             // 0 = all cores; the seeding and invalidation passes use them, the waves one
  float slice_height = 0.5f;   // metres (world z) of the horizontal slice picture pipelines write

  // Throws confmap::Error naming the option (prefixed by `context`) that is out of range.
  void Validate(const std::string& context = "esdf") const;
  // Also the limit the voxel size sets: max_distance at most 127 voxels (the sites' int8 offsets).
  void Validate(const std::string& context, float voxel_size) const;
};

template <class V>
void VisitFields(V& v, EsdfOptions& o) {
  v("enabled", o.enabled);
  v("variant", o.variant);
  v("max_distance", o.max_distance);
  v("min_weight", o.min_weight);
  v("fixed_band", o.fixed_band);
  v("min_change", o.min_change);
  v("threads", o.threads);
  v("slice_height", o.slice_height);
}

struct EsdfStats {
  std::size_t tsdf_blocks = 0;       // TSDF blocks that changed (incremental) or all of them (batch)
  std::size_t blocks_seeded = 0;     // ESDF blocks compared against the TSDF (changed ones and their neighbours)
  std::size_t blocks_scanned = 0;    // ESDF blocks searched for voxels of vanished surface voxels
  std::size_t sites_invalidated = 0; // surface voxels that vanished or moved away
  std::size_t voxels_raised = 0;     // voxels reset because their surface voxel was invalidated
  std::size_t voxels_lowered = 0;    // voxels taken from the lower wave's queue
  std::size_t esdf_blocks = 0;       // blocks in the ESDF layer afterwards
};

class EsdfIntegrator {
 public:
  explicit EsdfIntegrator(const EsdfOptions& options);
  const EsdfOptions& options() const { return options_; }

  // Brings `esdf` up to date with the TSDF blocks changed since the last call (takes the kEsdf
  // change bits; other consumers keep theirs). The ESDF must have
  // been built from this TSDF by earlier calls (or be empty while the TSDF is, too); TSDF blocks
  // removed since are not noticed (rebuild with UpdateAll then).
  EsdfStats Update(TsdfLayer& tsdf, EsdfLayer& esdf) const;

  // Rebuilds `esdf` from the whole TSDF; leaves the change bits alone.
  EsdfStats UpdateAll(const TsdfLayer& tsdf, EsdfLayer& esdf) const;

 private:
  EsdfOptions options_;
};

}  // namespace confmap
