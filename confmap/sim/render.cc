#include "confmap/sim/render.h"

#include <algorithm>
#include <cmath>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"

namespace confmap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Standard normal deviate for one pixel, from a counter-based hash (Box–Muller).
double Gaussian(uint64_t seed, uint64_t index) {
  const uint64_t a = Hash64(seed ^ Hash64(index)), b = Hash64(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>(b >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

void CheckRange(double value, double lo, double hi, const std::string& name, const char* expected) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) Fail("{}: expected {}, got {}", name, expected, value);
}

}  // namespace

void Validate(const CameraOptions& o, const std::string& prefix) {
  if (o.width < 16 || o.width > 8192) Fail("{}.width: expected 16 to 8192 pixels, got {}", prefix, o.width);
  if (o.height < 16 || o.height > 8192) Fail("{}.height: expected 16 to 8192 pixels, got {}", prefix, o.height);
  CheckRange(o.hfov_deg, 10, 160, prefix + ".hfov_deg", "10 to 160 degrees");
  CheckRange(o.baseline, 1e-3, 10, prefix + ".baseline", "0.001 to 10 metres");
  CheckRange(o.rate_hz, 1e-3, 1e4, prefix + ".rate_hz", "a positive frame rate");
}

Transform CameraRig::T_left_right() const {
  Transform T = Transform::Identity();
  T.translation() = Eigen::Vector3d(baseline, 0, 0);
  return T;
}

CameraRig MakeRig(const CameraOptions& o) {
  Validate(o);
  CameraRig rig;
  // Rounded to micro-pixels so that 90° gives exactly 360 px, not 360.00000000000006.
  const double f = std::round(0.5 * o.width / std::tan(0.5 * o.hfov_deg * kPi / 180) * 1e6) * 1e-6;
  rig.camera = PinholeCamera{f, f, 0.5 * (o.width - 1), 0.5 * (o.height - 1), o.width, o.height};
  rig.baseline = o.baseline;
  return rig;
}

void Validate(const ImageOptions& o, const std::string& prefix) {
  CheckRange(o.turbidity, 0, 20, prefix + ".turbidity", "0 to 20 per metre");
  CheckRange(o.backscatter, 0, 10, prefix + ".backscatter", "0 to 10");
  CheckRange(o.light_power, 0, 1e6, prefix + ".light_power", "a number >= 0");
  CheckRange(o.light_spot_exponent, 0, 1000, prefix + ".light_spot_exponent", "0 to 1000");
  CheckRange(o.light_x, -10, 10, prefix + ".light_x", "-10 to 10 metres");
  CheckRange(o.light_y, -10, 10, prefix + ".light_y", "-10 to 10 metres");
  CheckRange(o.light_z, -10, 10, prefix + ".light_z", "-10 to 10 metres");
  CheckRange(o.read_noise, 0, 255, prefix + ".read_noise", "0 to 255 DN");
  CheckRange(o.shot_noise, 0, 255, prefix + ".shot_noise", "0 to 255");
  if (o.supersample < 1 || o.supersample > 8) Fail("{}.supersample: expected 1 to 8, got {}", prefix, o.supersample);
  if (o.threads < 0) Fail("{}.threads: expected 0 (all cores) or more, got {}", prefix, o.threads);
}

cv::Mat RenderImage(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam,
                    const Transform& T_world_light, const ImageOptions& o, uint64_t noise_seed, cv::Mat* depth,
                    cv::Mat* regions) {
  Validate(o);
  cv::Mat image(camera.height, camera.width, CV_8U);
  if (depth) depth->create(camera.height, camera.width, CV_32F);
  if (regions) regions->create(camera.height, camera.width, CV_8U);
  const Eigen::Vector3d origin = T_world_cam.translation();
  const Eigen::Matrix3d R = T_world_cam.rotation();
  const Eigen::Vector3d light = T_world_light.translation(), beam = T_world_light.rotation().col(2);
  const double beta = o.turbidity, f = std::sqrt(camera.fx * camera.fy);
  const int n = o.supersample;
  const uint64_t texture_seed = scene.texture_seed();
  const double ambient = scene.ambient();

  // Exposure units reaching the sensor along one ray; also reports the hit for depth and regions.
  auto trace = [&](const Eigen::Vector3d& ray, std::optional<Hit>& hit) {
    hit = scene.Raycast(origin, ray);
    if (!hit) return o.backscatter;
    const double ray_norm = ray.norm(), range = hit->t * ray_norm;
    const Eigen::Vector3d p = origin + hit->t * ray, view = ray / ray_norm;
    const double cos_view = std::max(std::abs(hit->normal.dot(view)), 0.05);
    // Footprint across the pixel on the surface: the geometric mean of its two axes.
    const double footprint = range / (f * n) / std::sqrt(cos_view);
    const double albedo = Albedo(scene.MaterialAt(*hit, p), p, footprint, texture_seed);
    Eigen::Vector3d to_light = light - p;
    const double light_distance = std::max(to_light.norm(), 1e-3);
    to_light /= light_distance;
    const double cos_surface = std::max(0.0, hit->normal.dot(to_light));
    const double cos_beam = std::max(0.0, -to_light.dot(beam));
    const double spot = o.light_spot_exponent == 2.0 ? cos_beam * cos_beam : std::pow(cos_beam, o.light_spot_exponent);
    const double irradiance = o.light_power * spot * cos_surface /
                                  (light_distance * light_distance) * std::exp(-beta * light_distance) +
                              ambient * 0.5 * (1 + hit->normal.z());
    const double transmission = std::exp(-beta * range);
    return albedo * irradiance * transmission + o.backscatter * (1 - transmission);
  };

  ParallelFor(camera.height, o.threads, [&](std::size_t row) {
    const int v = static_cast<int>(row);
    uint8_t* out = image.ptr<uint8_t>(v);
    for (int u = 0; u < camera.width; ++u) {
      std::optional<Hit> hit;
      double exposure = 0;
      if (n == 1) {
        const Eigen::Vector3d ray = R * camera.Ray(u, v);
        exposure = trace(ray, hit);
        if (depth) depth->at<float>(v, u) = hit ? static_cast<float>(hit->t) : 0.0f;
        if (regions) regions->at<uint8_t>(v, u) = hit ? static_cast<uint8_t>(scene.RegionAt(*hit, origin + hit->t * ray)) : 0;
      } else {
        for (int sy = 0; sy < n; ++sy)
          for (int sx = 0; sx < n; ++sx)
            exposure += trace(R * camera.Ray(u + (sx + 0.5) / n - 0.5, v + (sy + 0.5) / n - 0.5), hit);
        exposure /= n * n;
        if (depth || regions) {
          const Eigen::Vector3d ray = R * camera.Ray(u, v);
          hit = scene.Raycast(origin, ray);
          if (depth) depth->at<float>(v, u) = hit ? static_cast<float>(hit->t) : 0.0f;
          if (regions) regions->at<uint8_t>(v, u) = hit ? static_cast<uint8_t>(scene.RegionAt(*hit, origin + hit->t * ray)) : 0;
        }
      }
      // Tone curve 1 − e^(−x): linear in the dark, saturating softly instead of clipping.
      const double dn = 255.0 * (1.0 - std::exp(-exposure));
      const double sigma = std::sqrt(o.read_noise * o.read_noise + o.shot_noise * dn);
      const double noisy = dn + sigma * Gaussian(noise_seed, static_cast<uint64_t>(v) * camera.width + u);
      out[u] = static_cast<uint8_t>(std::clamp(std::lround(noisy), 0L, 255L));
    }
  });
  return image;
}

StereoFrame RenderStereo(const Scene& scene, const CameraRig& rig, const Transform& T_world_left,
                         const ImageOptions& options, uint64_t noise_seed) {
  Transform T_left_light = Transform::Identity();
  T_left_light.translation() = Eigen::Vector3d(options.light_x, options.light_y, options.light_z);
  const Transform T_world_light = T_world_left * T_left_light;
  StereoFrame frame;
  frame.left = RenderImage(scene, rig.camera, T_world_left, T_world_light, options, Hash64(noise_seed * 2 + 0),
                           &frame.depth, &frame.regions);
  frame.right = RenderImage(scene, rig.camera, T_world_left * rig.T_left_right(), T_world_light, options,
                            Hash64(noise_seed * 2 + 1));
  return frame;
}

namespace {

// A copy of `depth` with every valid z replaced by perturb(z, n), n a deterministic standard
// Gaussian draw per pixel.
template <class Perturb>
cv::Mat PerturbDepth(const cv::Mat& depth, uint64_t seed, Perturb perturb) {
  CV_Assert(depth.type() == CV_32F);
  cv::Mat noisy = depth.clone();
  for (int v = 0; v < noisy.rows; ++v) {
    float* row = noisy.ptr<float>(v);
    for (int u = 0; u < noisy.cols; ++u) {
      const double z = row[u];
      if (z > 0) row[u] = perturb(z, Gaussian(seed, static_cast<uint64_t>(v) * noisy.cols + u));
    }
  }
  return noisy;
}

}  // namespace

cv::Mat AddDepthNoise(const cv::Mat& depth, double k, uint64_t seed) {
  return PerturbDepth(depth, seed,
                      [k](double z, double n) { return static_cast<float>(std::max(0.0, z + k * z * z * n)); });
}

cv::Mat AddDisparityNoise(const cv::Mat& depth, double focal_times_baseline, double sigma_px, uint64_t seed) {
  return PerturbDepth(depth, seed, [=](double z, double n) {
    const double d = focal_times_baseline / z + sigma_px * n;
    return d > 0 ? static_cast<float>(focal_times_baseline / d) : 0.0f;
  });
}

}  // namespace confmap::sim
