// What pixel confidence a stereo view gives a surface, by the range and the incidence it is seen
// at: the view planner's prediction of what a view would add to the map.
// Owns: the prior, the table learnt from the frames a robot has mapped, and the prediction.
// Does not own: the frames (pipeline/) or the planner that asks (view_planner.h).
#pragma once

#include <array>
#include <functional>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

// The prior: `best` up to near_range, falling linearly to 0 at far_range (turbid water and texture
// fade with distance), times the cosine of the angle between the ray and the surface normal (a
// slanted surface stretches the matching window across depths). A real matcher's response has
// another shape (docs/planner.md), so Observe learns it from the mapped frames: the mean
// confidence of the pixels that reached the map, per 0.5 m of range and 0.2 of cosine. Predict
// shrinks each cell's mean towards the prior by `prior_pixels` pseudo-pixels, so a cell seen
// little says little and an empty one gives the prior.
// Calls `visit(range, cos_incidence, confidence)` for every 4th pixel of a mapped frame (depth
// CV_32F metres, NaN or 0 where none reached the map; confidence CV_32F) that has a depth, a
// confidence and a normal: the incidence comes from the depth's own neighbours ±3 pixels away,
// and pixels at depth edges (occluding contours) are left out.
void ForEachSurfacePixel(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera,
                         const std::function<void(float range, float cos_incidence, float confidence)>& visit);

struct StereoConfidenceModel {
  float best = 0.9f;
  float near_range = 1.0f;  // metres
  float far_range = 6.0f;   // metres
  float prior_pixels = 200;

  static constexpr int kRangeCells = 12;  // 0.5 m each; the last takes everything further
  static constexpr int kIncidenceCells = 5;
  static constexpr float kRangeCell = 0.5f;

  float Prior(float range, float cos_incidence) const;
  float Predict(float range, float cos_incidence) const;

  // `best` from the map itself: the 90th percentile of its surface voxels' fused confidence, what
  // this water and these surfaces allow.
  void FitBest(const TsdfLayer& tsdf, float min_weight);

  // Learns from one mapped frame's pixels (ForEachSurfacePixel).
  void Observe(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera);
  double pixels() const;  // observed so far
  // The learnt table: cell (r, i) holds ranges [r, r + 1) · kRangeCell and cosines [i, i + 1) / kIncidenceCells.
  double cell_pixels(int r, int i) const { return count_[r * kIncidenceCells + i]; }
  float cell_mean(int r, int i) const;  // NaN where no pixel fell

 private:
  std::array<double, kRangeCells * kIncidenceCells> sum_{}, count_{};
};

}  // namespace confmap
