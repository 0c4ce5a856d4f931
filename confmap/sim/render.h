// Underwater image formation for a rectified stereo pair. Owns: the camera figures (field of view,
// resolution, baseline), the onboard light, the water (attenuation e^(−βr), backscatter
// B∞(1 − e^(−βr))), the sensor (tone curve, noise, 8 bits). Does not own: geometry and materials
// (scene.h, material.h), poses (trajectory.h), files (dataset.h).
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/sim/scene.h"

namespace confmap::sim {

// Defaults after the paper's 720×540 stereo camera. The field of view is the one in water (a flat
// port narrows the lens's in-air view by about the refractive index); 90° gives fx = fy = 360 px,
// a vertical field of view of 73.7°, and with the 0.1 m baseline 36 px of disparity at 1 m and
// 128 px at 0.28 m.
struct CameraOptions {
  int width = 720;          // pixels
  int height = 540;         // pixels
  double hfov_deg = 90.0;   // horizontal field of view in water; fx = fy = (width/2) / tan(hfov/2)
  double baseline = 0.10;   // metres; the right camera sits at +baseline along the left camera's x
  double rate_hz = 10.0;    // frames per second: frame k is stamped k / rate_hz after the start
};

template <class V>
void VisitFields(V& v, CameraOptions& o) {
  v("width", o.width);
  v("height", o.height);
  v("hfov_deg", o.hfov_deg);
  v("baseline", o.baseline);
  v("rate_hz", o.rate_hz);
}

// Throws confmap::Error naming `prefix`.field when a value is out of range.
void Validate(const CameraOptions& options, const std::string& prefix = "camera");

// A rectified pair: both cameras share the intrinsics and the orientation.
struct CameraRig {
  PinholeCamera camera;
  double baseline = 0.1;  // metres
  Transform T_left_right() const;
};

CameraRig MakeRig(const CameraOptions& options);

struct ImageOptions {
  double turbidity = 0.1;            // β in 1/m: radiance falls as e^(−βr) along the light's and the view's path
  double backscatter = 0.15;         // B∞: veiling light seen at infinite range, exposure units (0.15 → 36 DN)
  double light_power = 6.0;          // onboard light: exposure units on a white, head-on surface 1 m away
  double light_spot_exponent = 2.0;  // beam falloff cos(angle off the optical axis)^k; 2: half at 45°
  double light_x = 0.05;             // metres, light position in the left camera's frame: between the cameras
  double light_y = -0.10;            // metres: 10 cm above them
  double light_z = 0.0;              // metres
  double read_noise = 1.5;           // DN: Gaussian sensor noise σ
  double shot_noise = 0.05;          // DN² per DN: noise variance growing with the signal
  int supersample = 1;               // n×n rays per pixel (1: one ray through the pixel centre)
  int threads = 0;                   // rows rendered in parallel; 0 = all cores
};

template <class V>
void VisitFields(V& v, ImageOptions& o) {
  v("turbidity", o.turbidity);
  v("backscatter", o.backscatter);
  v("light_power", o.light_power);
  v("light_spot_exponent", o.light_spot_exponent);
  v("light_x", o.light_x);
  v("light_y", o.light_y);
  v("light_z", o.light_z);
  v("read_noise", o.read_noise);
  v("shot_noise", o.shot_noise);
  v("supersample", o.supersample);
  v("threads", o.threads);
}

void Validate(const ImageOptions& options, const std::string& prefix = "image");

struct StereoFrame {
  cv::Mat left, right;  // CV_8U, rectified
  cv::Mat depth;        // CV_32F z-depth at the left pixel centres, metres; 0 where no surface is seen
  cv::Mat regions;      // CV_8U Region label at the left pixel centres
};

// Renders the pair seen from T_world_left. The light moves with the rig; the ambient light is the
// scene's (Scene::ambient). `noise_seed` picks the
// sensor noise (use a different one per frame); the textures come from scene.texture_seed().
StereoFrame RenderStereo(const Scene& scene, const CameraRig& rig, const Transform& T_world_left,
                         const ImageOptions& options, uint64_t noise_seed);

// One camera of the pair. `T_world_light` places the light (its z axis is the beam axis). Depth
// (CV_32F) and regions (CV_8U) at the pixel centres are filled when asked for.
cv::Mat RenderImage(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam,
                    const Transform& T_world_light, const ImageOptions& options, uint64_t noise_seed,
                    cv::Mat* depth = nullptr, cv::Mat* regions = nullptr);

// Depth-sensor noise for tests and benchmarks: z + σ·n with σ = k·z², n standard normal and
// deterministic in (seed, pixel). Pixels without depth (0) stay without.
cv::Mat AddDepthNoise(const cv::Mat& depth, double k, uint64_t seed);

// Stereo-like depth noise: the disparity d = f·B / z gets σ_d pixels of Gaussian noise and
// z = f·B / (d + n) (so the error grows as z² and has stereo's long far-side tail). Noisy
// disparities ≤ 0 leave the pixel without depth. Deterministic in (seed, pixel).
cv::Mat AddDisparityNoise(const cv::Mat& depth, double focal_times_baseline, double sigma_px, uint64_t seed);

}  // namespace confmap::sim
