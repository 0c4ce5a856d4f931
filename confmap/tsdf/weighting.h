// The two policies of TSDF fusion (docs/method.md, items 4 and 5): how much one measurement counts
// (Weighting) and how a voxel's weight and confidence change when it is fused (WeightUpdate), once
// per voxel per frame. Both integrators call these; adding a variant means one enum value, one case
// here and a test of its formula.
#pragma once

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/map/voxels.h"

namespace confmap {

enum class Weighting {
  kConstant,                 // ω = 1
  kInverseSquare,            // Voxblox: 1/z², linear drop-off behind the surface
  kConfidence,               // the paper: C₁ in front, C₂ behind
  kConfidenceInverseSquare,  // the product of the two
};

enum class WeightUpdate {
  kAccumulate,  // Voxblox: Ω ← min(Ω + ω, Ω_max); confidence reported = Ω
  kAverage,     // the paper: Ω ← min((Ω + ω)/2, Ω_max), Ω₁ = ω; confidence reported = Ω
  kDecoupled,   // Ω accumulates for the distance; confidence ← (confidence + ω_C)/2 on its own
};

template <>
struct EnumNames<Weighting> {
  static const std::vector<std::pair<Weighting, std::string>>& Get();
};
template <>
struct EnumNames<WeightUpdate> {
  static const std::vector<std::pair<WeightUpdate, std::string>>& Get();
};

// What a weighting may look at for one voxel and one measurement.
struct WeightInputs {
  float sdf;               // ρ, untruncated projective signed distance (metres)
  float truncation;        // τ
  float drop_off;          // η, where the behind-surface drop-off starts (= voxel size)
  float depth;             // z of the measured point in the camera frame
  float confidence_voxel;  // C₁: confidence of the pixel the voxel projects to
  float confidence_point;  // C₂: confidence of the pixel of the measured point q
};

// The paper's confidence weight alone (C₁ in front of −η, C₂ behind, 0 past −τ): what the
// `decoupled` update averages into the voxel's confidence.
inline float ConfidenceWeight(const WeightInputs& in) {
  if (in.sdf <= -in.truncation) return 0.0f;
  return in.sdf > -in.drop_off ? in.confidence_voxel : in.confidence_point;
}

// Voxblox's quadratic weight: 1/z² in front of −η, falling linearly to 0 at −τ.
inline float InverseSquareWeight(const WeightInputs& in) {
  const float w = 1.0f / (in.depth * in.depth);
  if (in.sdf > -in.drop_off) return w;
  return w * (in.sdf + in.truncation) / (in.truncation - in.drop_off);
}

// ω for one voxel; 0 behind the truncation band (ρ ≤ −τ). Inline: it runs once per voxel update.
inline float ComputeWeight(Weighting weighting, const WeightInputs& in) {
  if (in.sdf <= -in.truncation) return 0.0f;
  switch (weighting) {
    case Weighting::kConstant:
      return 1.0f;
    case Weighting::kInverseSquare:
      return InverseSquareWeight(in);
    case Weighting::kConfidence:
      return ConfidenceWeight(in);
    case Weighting::kConfidenceInverseSquare:
      return ConfidenceWeight(in) * InverseSquareWeight(in);
  }
  return 0.0f;
}

// Fuses one measurement: truncated distance `sdf` with weight ω, confidence weight ω_C, intensity.
// The averaging rules start from the first measurement (Ω₁ = ω, confidence₁ = ω_C): averaging
// with an unobserved voxel's 0 would count "never seen" as a confidence-0 observation, halving
// every new surface and making confidence grow with revisits, which the rule exists to avoid.
// A measurement is one frame (observations 1, no spread of its own) or, when maps merge, a whole
// voxel with its own variance and observation count.
//
// The variance follows Φ's recursion with the old weight Ω as the past's: with T = Ω + ω and
// δ = ρ − Φ, Φ' = Φ + (ω/T)·δ and var' = (Ω·var + ω·var_ρ)/T + (Ω·ω/T²)·δ² (West's weighted update
// in normalised form: no difference of large sums, so float holds it over 10⁴ updates).
inline void FuseVoxel(TsdfVoxel& voxel, WeightUpdate update, float max_weight, float sdf, float weight,
                      float confidence_weight, float intensity, float sdf_variance = 0.0f, int observations = 1) {
  const float total = voxel.weight + weight;
  if (total <= 0.0f) return;
  const bool first = voxel.weight <= 0.0f;
  const float inv_total = 1.0f / total;
  const float delta = sdf - voxel.distance;
  if (first) {
    voxel.distance_variance = sdf_variance;
    voxel.observations = 0;
  } else {
    const float past = voxel.weight * inv_total, now = weight * inv_total;
    voxel.distance_variance = past * voxel.distance_variance + now * sdf_variance + past * now * delta * delta;
  }
  voxel.observations = static_cast<uint16_t>(std::min(static_cast<int>(voxel.observations) + observations, 65535));
  voxel.distance = (voxel.weight * voxel.distance + weight * sdf) * inv_total;
  const float fused_intensity = (voxel.weight * voxel.intensity + weight * intensity) * inv_total;
  voxel.intensity = static_cast<uint8_t>(fused_intensity + 0.5f);
  switch (update) {
    case WeightUpdate::kAccumulate:
      voxel.weight = std::min(total, max_weight);
      voxel.confidence = voxel.weight;
      break;
    case WeightUpdate::kAverage:
      voxel.weight = std::min(first ? weight : 0.5f * total, max_weight);
      voxel.confidence = voxel.weight;
      break;
    case WeightUpdate::kDecoupled:
      voxel.weight = std::min(total, max_weight);
      voxel.confidence = first ? confidence_weight : 0.5f * (voxel.confidence + confidence_weight);
      break;
  }
}

// One frame's evidence for one voxel: every ray of the frame that crosses it, summed, so that a
// voxel is fused once per frame however many rays cross it (the averaging rules count frames,
// not rays: fused ray by ray, a voxel would hold the last ray in raster order). Sums are in
// double and in the caller's fixed order, so results do not depend on the thread count.
struct VoxelObservation {
  double weight = 0;              // Σ ω of the rays (a ray stands for `points` measured points)
  double weighted_sdf = 0;        // Σ ω ρ
  double weighted_intensity = 0;  // Σ ω I
  double confidence_weight = 0;   // Σ n ω_C
  int points = 0;                 // Σ n, the measured points behind the rays

  void Add(float sdf, float ray_weight, float ray_confidence_weight, float intensity, int ray_points) {
    weight += ray_weight;
    weighted_sdf += static_cast<double>(ray_weight) * sdf;
    weighted_intensity += static_cast<double>(ray_weight) * intensity;
    confidence_weight += static_cast<double>(ray_points) * ray_confidence_weight;
    points += ray_points;
  }
};

// Fuses a frame's summed observation with FuseVoxel: the weighted mean distance and intensity,
// with the summed weight under `accumulate` and `decoupled` (Voxblox merged: many points count
// more than one) and, under `average`, the mean weight of one point, since that rule tracks what
// one measurement is worth rather than how many there were. The confidence weight is the mean
// per point. Without an intensity image the voxel keeps its own.
inline void FuseObservation(TsdfVoxel& voxel, WeightUpdate update, float max_weight, const VoxelObservation& obs,
                            bool has_intensity) {
  if (!(obs.weight > 0.0) || obs.points <= 0) return;
  const float sdf = static_cast<float>(obs.weighted_sdf / obs.weight);
  const float intensity = has_intensity ? static_cast<float>(obs.weighted_intensity / obs.weight) : voxel.intensity;
  const float weight = static_cast<float>(update == WeightUpdate::kAverage ? obs.weight / obs.points : obs.weight);
  const float confidence_weight = static_cast<float>(obs.confidence_weight / obs.points);
  FuseVoxel(voxel, update, max_weight, sdf, weight, confidence_weight, intensity);
}

}  // namespace confmap
