// The confidence a surface voxel reports (surface_voxels.ply, the map confidence AUC, Python, ROS).
// Owns: how the voxel's mean pixel confidence, its distance spread and its observation count make
// one number. Does not own: the statistics themselves (tsdf/weighting.h keeps them) or the mesh
// thresholds, which stay on the mean pixel confidence.
//
//   pixel_mean   the paper's: the running mean of the pixel confidences that hit the voxel
//   consistency  pixel_mean / (1 + SE² / (s·μ)²) with SE² = (σ² + (s₀·μ)²) / n: the squared
//                standard error of the voxel's distance from its n frames, whose spread σ is
//                taken as at least the prior s₀ (one frame shows no spread); lower where the
//                frames disagree and where few saw it (docs/confidence.md)
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/map/voxels.h"

namespace confmap {

enum class VoxelConfidenceMode { kPixelMean, kConsistency };

template <>
struct EnumNames<VoxelConfidenceMode> {
  static const std::vector<std::pair<VoxelConfidenceMode, std::string>>& Get() {
    static const std::vector<std::pair<VoxelConfidenceMode, std::string>> names{
        {VoxelConfidenceMode::kPixelMean, "pixel_mean"}, {VoxelConfidenceMode::kConsistency, "consistency"}};
    return names;
  }
};

struct VoxelConfidenceOptions {
  VoxelConfidenceMode mode = VoxelConfidenceMode::kConsistency;
  float spread_voxels = 0.5f;        // s: a standard error of s voxels halves the confidence
  float prior_spread_voxels = 1.0f;  // s₀: the spread one frame is taken to have, in voxels
};

template <class V>
void VisitFields(V& v, VoxelConfidenceOptions& o) {
  v("mode", o.mode);
  v("spread_voxels", o.spread_voxels);
  v("prior_spread_voxels", o.prior_spread_voxels);
}

// The reported confidence of `v` on a grid of `voxel_size`. A voxel without statistics (loaded
// from a format-1 map file) reports its mean pixel confidence.
inline float ReportedConfidence(const TsdfVoxel& v, const VoxelConfidenceOptions& o, float voxel_size) {
  if (o.mode == VoxelConfidenceMode::kPixelMean || std::isnan(v.distance_variance) || v.observations == 0)
    return v.confidence;
  const float scale = o.spread_voxels * voxel_size, prior = o.prior_spread_voxels * voxel_size;
  const float standard_error2 = (v.distance_variance + prior * prior) / static_cast<float>(v.observations);
  return v.confidence / (1.0f + standard_error2 / (scale * scale));
}

}  // namespace confmap
