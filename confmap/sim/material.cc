#include "confmap/sim/material.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace confmap::sim {
namespace {

double Fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Gradient (Perlin) noise in about [−1, 1] with unit lattice spacing: zero at lattice points and
// free of the flat plateaus that make value noise look blocky.
double GradientNoise(const Eigen::Vector3d& p, uint64_t seed) {
  // Perlin's twelve cube-edge directions, four repeated to make sixteen (a mask, not a division).
  static const double kGradients[16][3] = {{1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {1, 0, 1},  {-1, 0, 1},
                                           {1, 0, -1}, {-1, 0, -1}, {0, 1, 1}, {0, -1, 1}, {0, 1, -1}, {0, -1, -1},
                                           {1, 1, 0}, {-1, 1, 0}, {0, -1, 1}, {0, -1, -1}};
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy), iz = static_cast<int64_t>(fz);
  const double rx = p.x() - fx, ry = p.y() - fy, rz = p.z() - fz;
  // A 32-bit lattice hash (murmur3's finaliser over a linear mix of the cell's corners): the
  // noise's hottest lines.
  const uint32_t s32 = static_cast<uint32_t>(seed ^ (seed >> 32));
  const uint32_t hx[2] = {static_cast<uint32_t>(ix) * 0x8da6b343u, static_cast<uint32_t>(ix + 1) * 0x8da6b343u};
  const uint32_t hy[2] = {static_cast<uint32_t>(iy) * 0xd8163841u, static_cast<uint32_t>(iy + 1) * 0xd8163841u};
  const uint32_t hz[2] = {static_cast<uint32_t>(iz) * 0xcb1ab31fu ^ s32, static_cast<uint32_t>(iz + 1) * 0xcb1ab31fu ^ s32};
  auto corner = [&](int dx, int dy, int dz) {
    uint32_t h = hx[dx] ^ hy[dy] ^ hz[dz];
    h ^= h >> 16;
    h *= 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    const double* g = kGradients[h & 15];
    return g[0] * (rx - dx) + g[1] * (ry - dy) + g[2] * (rz - dz);
  };
  const double tx = Fade(rx), ty = Fade(ry), tz = Fade(rz);
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  const double x00 = lerp(corner(0, 0, 0), corner(1, 0, 0), tx), x10 = lerp(corner(0, 1, 0), corner(1, 1, 0), tx);
  const double x01 = lerp(corner(0, 0, 1), corner(1, 0, 1), tx), x11 = lerp(corner(0, 1, 1), corner(1, 1, 1), tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

// Each octave sees the world turned a different way, so no lattice axis lines up with a wall.
Eigen::Vector3d Turn(const Eigen::Vector3d& p, int octave) {
  static const Eigen::Matrix3d kTurns[3] = {
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
      Eigen::AngleAxisd(1.7, Eigen::Vector3d(-2, 1, 1).normalized()).toRotationMatrix(),
      Eigen::AngleAxisd(2.4, Eigen::Vector3d(1, -3, 2).normalized()).toRotationMatrix()};
  return kTurns[octave % 3] * p;
}

double SmoothStep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

uint64_t Hash64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::array<uint8_t, 3> RegionColor(Region region) {
  switch (region) {
    case Region::kNone: return {0, 0, 0};
    case Region::kFloor: return {170, 150, 110};
    case Region::kWall: return {150, 160, 175};
    case Region::kTexturePoor: return {60, 40, 40};
    case Region::kObject: return {220, 120, 40};
    case Region::kSeabed: return {140, 125, 90};
    case Region::kPillar: return {120, 120, 120};
    case Region::kRock: return {90, 100, 80};
  }
  return {255, 0, 255};
}

double Albedo(const Material& m, const Eigen::Vector3d& p, double footprint, uint64_t seed) {
  // Octaves from coarsest down to finest, each with amplitude ∝ wavelength^0.2 (texture at every
  // scale, not only the coarse one); an octave fades
  // out between 4 and 2 footprints per wavelength (below Nyquist it would only alias). The sum is
  // normalised by all octaves' power, so distant texture loses contrast as a real camera's would.
  constexpr double kAmplitudeStep = 0.8705505632961241;  // 2^−0.2
  double sum = 0, power = 0, amplitude = 1;
  int octave = 0;
  for (double lambda = m.coarsest; lambda >= m.finest * 0.999 && octave < 12;
       lambda *= 0.5, amplitude *= kAmplitudeStep, ++octave) {
    power += amplitude * amplitude;
    const double weight = SmoothStep(2.0, 4.0, lambda / std::max(footprint, 1e-9));
    if (weight > 0) sum += weight * amplitude * GradientNoise(Turn(p, octave) / lambda, Hash64(seed + 0x51ed27 * (octave + 1)));
  }
  const double texture = power > 0 ? 1.5 * sum / std::sqrt(power) : 0.0;  // standard deviation about 0.3
  double a = m.albedo * (1 + m.contrast * 2.0 * texture);
  if (m.blotches > 0) {
    const double lambda = m.coarsest * 0.35;
    const double n = 0.7 * GradientNoise(Turn(p, 1) / lambda, Hash64(seed ^ 0xb10c)) +
                     0.3 * GradientNoise(Turn(p, 2) * 2 / lambda, Hash64(seed ^ 0xb10d));
    const double edge = std::max(0.03, 0.5 * footprint / lambda);  // edge no sharper than a pixel
    a *= 1 - m.blotches * SmoothStep(0.1 - edge, 0.1 + edge, n);
  }
  return std::clamp(a, 0.005, 1.0);
}

}  // namespace confmap::sim

namespace confmap {
const std::vector<std::pair<sim::Region, std::string>>& EnumNames<sim::Region>::Get() {
  using sim::Region;
  static const std::vector<std::pair<Region, std::string>> names{
      {Region::kNone, "none"},     {Region::kFloor, "floor"},   {Region::kWall, "wall"},
      {Region::kTexturePoor, "texture_poor"}, {Region::kObject, "object"}, {Region::kSeabed, "seabed"},
      {Region::kPillar, "pillar"}, {Region::kRock, "rock"}};
  return names;
}
}  // namespace confmap
