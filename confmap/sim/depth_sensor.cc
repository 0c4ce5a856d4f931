#include "confmap/sim/depth_sensor.h"

#include <cmath>

#include "confmap/core/error.h"
#include "confmap/sim/material.h"
#include "confmap/sim/render.h"

namespace confmap::sim {

void Validate(const DepthSensorOptions& o, const std::string& context) {
  if (!(std::isfinite(o.disparity_noise_px) && o.disparity_noise_px >= 0))
    Fail("{}.disparity_noise_px: expected 0 or more pixels, got {}", context, o.disparity_noise_px);
  if (!(o.mismatch_share >= 0 && o.mismatch_share <= 1))
    Fail("{}.mismatch_share: expected a share in [0, 1], got {}", context, o.mismatch_share);
  if (!(std::isfinite(o.confidence_scale) && o.confidence_scale > 0))
    Fail("{}.confidence_scale: expected a positive number of metres, got {}", context, o.confidence_scale);
  for (double v : {o.offset_x, o.offset_y, o.offset_z})
    if (!(std::isfinite(v) && std::abs(v) <= 1.0)) Fail("{}.offset_x/y/z: expected metres within ±1, got {}", context, v);
  if (!(std::isfinite(o.tilt_deg) && std::abs(o.tilt_deg) <= 45))
    Fail("{}.tilt_deg: expected degrees within ±45, got {}", context, o.tilt_deg);
}

SensorDepth SenseDepth(const cv::Mat& true_depth, double focal_times_baseline, const DepthSensorOptions& o,
                       uint64_t seed) {
  CV_Assert(true_depth.type() == CV_32F);
  SensorDepth out;
  out.depth = AddDisparityNoise(true_depth, focal_times_baseline, o.disparity_noise_px, seed);
  out.confidence = cv::Mat(true_depth.size(), CV_32F, cv::Scalar(0));
  const uint64_t mismatch_seed = Hash64(seed ^ 0x6d69736d61746368ULL);
  for (int v = 0; v < out.depth.rows; ++v) {
    float* z_row = out.depth.ptr<float>(v);
    float* c_row = out.confidence.ptr<float>(v);
    for (int u = 0; u < out.depth.cols; ++u) {
      float& z = z_row[u];
      if (!(z > 0)) continue;
      const double sigma_z = static_cast<double>(z) * z * o.disparity_noise_px / focal_times_baseline;
      const double ratio = sigma_z / o.confidence_scale;
      double confidence = 1.0 / (1.0 + ratio * ratio);
      const uint64_t h = Hash64(mismatch_seed + static_cast<uint64_t>(v) * out.depth.cols + u);
      const double draw = static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
      if (draw < o.mismatch_share) {
        // The draw itself, spread over [0, share), gives the size and the side of the mismatch.
        const double t = draw / o.mismatch_share;
        const double factor = t < 0.5 ? 0.7 + 0.4 * t : 1.1 + 0.4 * (t - 0.5);
        z = static_cast<float>(z * factor);
        confidence *= 0.1;
      }
      c_row[u] = static_cast<float>(confidence);
    }
  }
  return out;
}

}  // namespace confmap::sim
