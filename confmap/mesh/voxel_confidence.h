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
//   neighbourhood (the default) consistency, where the error the voxel is taken to have also
//                weighs its offset from the plane its neighbours' surface points agree on: the
//                plane and the voxel's own mean are two estimates of the surface, each with its
//                variance, and the reported error is the expected squared error of Φ given both
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/map/voxels.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

enum class VoxelConfidenceMode { kPixelMean, kConsistency, kNeighbourhood };

template <>
struct EnumNames<VoxelConfidenceMode> {
  static const std::vector<std::pair<VoxelConfidenceMode, std::string>>& Get() {
    static const std::vector<std::pair<VoxelConfidenceMode, std::string>> names{
        {VoxelConfidenceMode::kPixelMean, "pixel_mean"},
        {VoxelConfidenceMode::kConsistency, "consistency"},
        {VoxelConfidenceMode::kNeighbourhood, "neighbourhood"}};
    return names;
  }
};

struct VoxelConfidenceOptions {
  VoxelConfidenceMode mode = VoxelConfidenceMode::kNeighbourhood;
  float spread_voxels = 0.15f;        // s: an expected error of s voxels halves the confidence
  float prior_spread_voxels = 1.0f;   // s₀: the spread one frame is taken to have, in voxels
  float neighbourhood_voxels = 6.0f;  // radius of the neighbourhood whose plane a voxel is held to
  // The voxels a neighbourhood's plane is made of: those of at least this weight and mean pixel
  // confidence (the stereo Mapper sets its mesh thresholds, 0.5 and 0.5), whatever the thresholds
  // a cloud is exported under, so a voxel reports the same in every export.
  float neighbour_min_weight = 1e-4f;
  float neighbour_min_confidence = 0.0f;
};

template <class V>
void VisitFields(V& v, VoxelConfidenceOptions& o) {
  v("mode", o.mode);
  v("spread_voxels", o.spread_voxels);
  v("prior_spread_voxels", o.prior_spread_voxels);
  v("neighbourhood_voxels", o.neighbourhood_voxels);
  v("neighbour_min_weight", o.neighbour_min_weight);
  v("neighbour_min_confidence", o.neighbour_min_confidence);
}

// Whether `v` is one of the voxels a neighbourhood's plane is made of.
inline bool IsNeighbourhoodVoxel(const TsdfVoxel& v, const VoxelConfidenceOptions& o) {
  return !v.free_space && v.weight > 0 && v.weight >= o.neighbour_min_weight && v.confidence >= o.neighbour_min_confidence;
}

// The squared standard error of the voxel's distance, SE² = (σ² + (s₀·μ)²) / n; a voxel without
// statistics counts as one frame of the prior spread.
inline float DistanceStandardError2(const TsdfVoxel& v, const VoxelConfidenceOptions& o, float voxel_size) {
  const float prior = o.prior_spread_voxels * voxel_size;
  if (std::isnan(v.distance_variance) || v.observations == 0) return prior * prior;
  return (v.distance_variance + prior * prior) / static_cast<float>(v.observations);
}

// The reported confidence of `v` on a grid of `voxel_size` from the voxel alone: pixel_mean, or
// consistency (also what neighbourhood reports for a voxel without enough neighbours). A voxel
// without statistics (loaded from a format-1 map file) reports its mean pixel confidence.
inline float ReportedConfidence(const TsdfVoxel& v, const VoxelConfidenceOptions& o, float voxel_size) {
  if (o.mode == VoxelConfidenceMode::kPixelMean || std::isnan(v.distance_variance) || v.observations == 0)
    return v.confidence;
  const float scale = o.spread_voxels * voxel_size;
  return v.confidence / (1.0f + DistanceStandardError2(v, o, voxel_size) / (scale * scale));
}

// The reported confidence of each of `voxels` (surface voxels of `layer`, in any order) under
// `o.mode`; neighbourhood takes as neighbours those of `voxels` within o.neighbourhood_voxels that
// IsNeighbourhoodVoxel, so `voxels` must hold every such surface voxel near the ones asked about.
std::vector<float> ReportedConfidences(const TsdfLayer& layer, const std::vector<GlobalVoxelIndex>& voxels,
                                       const VoxelConfidenceOptions& o);

}  // namespace confmap
