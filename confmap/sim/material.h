// What a simulated surface looks like and what it is. Owns: the region labels tests and metrics
// group surfaces by, and the procedural albedo (value noise at several scales, band-limited to the
// pixel footprint so that stereo pairs do not alias differently). Does not own: geometry (scene.h),
// light and water (render.h).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "confmap/core/options.h"

namespace confmap::sim {

// Labels written into region images (the numeric value is the label) and used by RegionNear.
enum class Region : uint8_t {
  kNone = 0,         // no surface (open water)
  kFloor = 1,        // tank floor, texture-rich
  kWall = 2,         // tank walls
  kTexturePoor = 3,  // the dark, nearly uniform floor patch
  kObject = 4,       // pipes, boxes, spheres in the tank
  kSeabed = 5,       // fjord seabed
  kPillar = 6,       // fjord pier pillars
  kRock = 7,         // fjord rocks
};
constexpr int kRegionCount = 8;

// A colour per region for ground-truth meshes and debug pictures.
std::array<uint8_t, 3> RegionColor(Region region);

struct Material {
  Region region = Region::kObject;
  double albedo = 0.5;      // mean reflectance in [0, 1]
  double contrast = 0.6;    // texture amplitude relative to the mean: albedo·(1 ± contrast)
  double coarsest = 0.5;    // metres: wavelength of the coarsest noise octave
  double finest = 0.01;     // metres: wavelength below which no octave is added
  double blotches = 0.3;    // darkening in [0, 1] of sharp-edged blotches (paint, rust, algae) over ~40% of the area
};

// splitmix64's finaliser: the counter-based hash behind textures and sensor noise, so that results
// depend only on (seed, position), never on thread scheduling.
uint64_t Hash64(uint64_t x);

// Reflectance at world point p for a pixel footprint (metres on the surface) of `footprint`;
// octaves finer than about three footprints fade out. Deterministic in (p, seed).
double Albedo(const Material& material, const Eigen::Vector3d& p, double footprint, uint64_t seed);

}  // namespace confmap::sim

namespace confmap {
template <>
struct EnumNames<sim::Region> {
  static const std::vector<std::pair<sim::Region, std::string>>& Get();
};
}  // namespace confmap
