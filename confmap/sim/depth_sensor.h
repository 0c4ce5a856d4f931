// A stereo depth camera's output, as a ZED on an ROV would publish it: the left camera's true
// depth with stereo's noise, a few gross mismatches, and a per-pixel confidence that says which
// pixels to trust. Owns: that noise model and that confidence. Does not own: rendering the true
// depth (render.h) or writing it anywhere (dataset.h, ros/).
//
//   depth       z = f·B / (f·B/z_true + σ_d·n): disparity noise, so the error grows as z²
//   mismatches  a share of the pixels (chosen per pixel and frame) put 10–30 % nearer or farther
//   confidence  1 / (1 + (σ_z / s)²) with σ_z = z²·σ_d / (f·B), the depth's expected error;
//               a mismatch gets a tenth of that (a sensor's confidence knows a failed match)
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "confmap/core/confidence_convention.h"
#include "confmap/core/options.h"

namespace confmap::sim {

enum class DepthEncoding { k32FC1, k16UC1 };

}  // namespace confmap::sim

namespace confmap {
template <>
struct EnumNames<sim::DepthEncoding> {
  static const std::vector<std::pair<sim::DepthEncoding, std::string>>& Get() {
    static const std::vector<std::pair<sim::DepthEncoding, std::string>> names{{sim::DepthEncoding::k32FC1, "32FC1"},
                                                                              {sim::DepthEncoding::k16UC1, "16UC1"}};
    return names;
  }
};
}  // namespace confmap

namespace confmap::sim {

struct DepthSensorOptions {
  bool enabled = false;              // simulate --with-depth: write the sensor's depth and confidence
  double disparity_noise_px = 0.25;  // σ_d, pixels
  double mismatch_share = 0.02;      // share of the pixels that are gross mismatches
  double confidence_scale = 0.05;    // s, metres: an expected error of s halves the confidence
  // Bags: 32FC1 metres or 16UC1 millimetres (depth_image_proc's conventions), and the confidence's
  // convention (unit, or zed: 0–100, lower = more confident).
  DepthEncoding encoding = DepthEncoding::k32FC1;
  ConfidenceConvention confidence_convention = ConfidenceConvention::kUnit;
  // Bags: the depth camera's place on the rig, metres in the left camera's frame and a tilt about
  // its x axis; zero = depth registered to the left camera (its frame_id). Otherwise the depth
  // comes from a camera of its own, with its own frame_id and a static TF from the left camera.
  double offset_x = 0, offset_y = 0, offset_z = 0, tilt_deg = 0;

  bool Registered() const { return offset_x == 0 && offset_y == 0 && offset_z == 0 && tilt_deg == 0; }
};

template <class V>
void VisitFields(V& v, DepthSensorOptions& o) {
  v("enabled", o.enabled);
  v("disparity_noise_px", o.disparity_noise_px);
  v("mismatch_share", o.mismatch_share);
  v("confidence_scale", o.confidence_scale);
  v("encoding", o.encoding);
  v("confidence_convention", o.confidence_convention);
  v("offset_x", o.offset_x);
  v("offset_y", o.offset_y);
  v("offset_z", o.offset_z);
  v("tilt_deg", o.tilt_deg);
}

// Throws confmap::Error naming `context.field` and what was expected.
void Validate(const DepthSensorOptions& options, const std::string& context);

struct SensorDepth {
  cv::Mat depth;       // CV_32F metres, 0 = none
  cv::Mat confidence;  // CV_32F in [0, 1], 0 where there is no depth
};

// The sensor's view of `true_depth` (CV_32F metres, 0 = none) for a rig of focal_times_baseline
// = f·B (pixels·metres); deterministic in (seed, pixel).
SensorDepth SenseDepth(const cv::Mat& true_depth, double focal_times_baseline, const DepthSensorOptions& options,
                       uint64_t seed);

}  // namespace confmap::sim
