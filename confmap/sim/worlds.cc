#include "confmap/sim/worlds.h"

#include <cmath>

#include "confmap/core/error.h"
#include "confmap/sim/heightfield.h"

namespace confmap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSunk = 0.01;  // metres objects sink into the floor, so no sliver of water lies under them

// Uniform in [0, 1) from (seed, index).
double Uniform(uint64_t seed, uint64_t index) {
  return static_cast<double>(Hash64(seed ^ Hash64(index)) >> 11) * (1.0 / 9007199254740992.0);
}

void CheckRange(double value, double lo, double hi, const std::string& name, const char* expected) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) Fail("{}: expected {}, got {}", name, expected, value);
}

Material WallMaterial() { return {Region::kWall, 0.55, 0.6, 0.6, 0.008, 0.35}; }
Material FloorMaterial() { return {Region::kFloor, 0.40, 0.7, 0.4, 0.006, 0.30}; }
Material DarkPatchMaterial() { return {Region::kTexturePoor, 0.06, 0.03, 2.0, 0.5, 0.0}; }
Material ObjectMaterial(double albedo) { return {Region::kObject, albedo, 0.5, 0.3, 0.005, 0.4}; }

}  // namespace

void Validate(const TankOptions& o, const std::string& prefix) {
  CheckRange(o.length, 8, 1000, prefix + ".length", "8 to 1000 metres");
  CheckRange(o.width, 3, 1000, prefix + ".width", "3 to 1000 metres");
  CheckRange(o.depth, 0.8, 100, prefix + ".depth", "0.8 to 100 metres");
  CheckRange(o.patch_start, 0, 1, prefix + ".patch_start", "a share of the length in [0, 1]");
  CheckRange(o.patch_length, 0.1, o.length, prefix + ".patch_length", "0.1 metres up to the tank's length");
  CheckRange(o.patch_width, 0.1, o.width, prefix + ".patch_width", "0.1 metres up to the tank's width");
  CheckRange(o.ambient, 0, 100, prefix + ".ambient", "a number >= 0");
}

void Validate(const FjordOptions& o, const std::string& prefix) {
  CheckRange(o.length, 5, 1000, prefix + ".length", "5 to 1000 metres");
  CheckRange(o.width, 8, 1000, prefix + ".width", "8 to 1000 metres");
  CheckRange(o.depth, 2, 200, prefix + ".depth", "2 to 200 metres");
  CheckRange(o.relief, 0, 0.3 * o.depth, prefix + ".relief", "0 to 0.3 of the depth");
  CheckRange(o.cell, 0.01, 2, prefix + ".cell", "0.01 to 2 metres");
  const double cells = (o.length + 20) / o.cell * (o.width / o.cell);
  if (cells > 4e6) Fail("{}.cell: {} m gives {:.0f} seabed cells, more than 4 million", prefix, o.cell, cells);
  if (o.pillars < 0 || o.pillars > 200) Fail("{}.pillars: expected 0 to 200, got {}", prefix, o.pillars);
  if (o.rocks < 0 || o.rocks > 1000) Fail("{}.rocks: expected 0 to 1000, got {}", prefix, o.rocks);
  CheckRange(o.ambient, 0, 100, prefix + ".ambient", "a number >= 0");
}

World MakeTank(const TankOptions& o, uint64_t seed) {
  Validate(o);
  const double L = o.length, W = o.width, D = o.depth;
  World world;
  world.name = "tank";
  world.water = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(L, W, D));
  Scene& scene = world.scene;
  scene.set_texture_seed(Hash64(seed ^ 0x7a11c));
  scene.set_ambient(o.ambient);
  scene.Add(std::make_shared<Basin>(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(L, W, D)), WallMaterial());
  scene.AddPatch({Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1e-3), Eigen::Vector3d(L + 1, W + 1, 1e-3)),
                  Eigen::Vector3d::UnitZ(), FloorMaterial()});
  if (o.dark_patch) {
    const double x0 = o.patch_start * (L - o.patch_length);
    scene.AddPatch({Eigen::AlignedBox3d(Eigen::Vector3d(x0, 0, -1e-3), Eigen::Vector3d(x0 + o.patch_length, o.patch_width, 1e-3)),
                    Eigen::Vector3d::UnitZ(), DarkPatchMaterial()});
  }
  if (o.objects) {
    // Along the walls, inside the strip a lap's camera looks at; nothing taller than 0.6 m.
    auto box = [&](double x0, double y0, double x1, double y1, double top, double albedo) {
      scene.Add(std::make_shared<Box>(Eigen::Vector3d(x0, y0, -kSunk), Eigen::Vector3d(x1, y1, top)), ObjectMaterial(albedo));
    };
    auto sphere = [&](double x, double y, double r, double albedo) {
      scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(x, y, r - kSunk), r), ObjectMaterial(albedo));
    };
    auto pipe = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, double r, double half, double albedo) {
      scene.Add(std::make_shared<Cylinder>(centre, axis, r, half), ObjectMaterial(albedo));
    };
    box(0.15 * L, 0.3, 0.15 * L + 1.0, 0.9, 0.5, 0.45);
    sphere(0.25 * L, 0.7, 0.3, 0.55);
    pipe({0.55 * L, 0.6, 0.12 - kSunk}, Eigen::Vector3d::UnitX(), 0.12, 1.5, 0.6);
    pipe({0.7 * L, 0.45, 0.5 * (D - kSunk)}, Eigen::Vector3d::UnitZ(), 0.1, 0.5 * (D + kSunk), 0.65);
    pipe({L - 0.6, 0.5 * W, 0.15 - kSunk}, Eigen::Vector3d::UnitY(), 0.15, std::min(1.2, 0.5 * W - 0.3), 0.5);
    box(0.3, 0.5 * W - 0.5, 0.9, 0.5 * W + 0.5, 0.6, 0.5);
    box(0.8 * L, W - 0.9, 0.8 * L + 1.2, W - 0.3, 0.4, 0.4);
    sphere(0.45 * L, W - 0.7, 0.35, 0.5);
    sphere(0.62 * L, W - 0.6, 0.25, 0.6);
  }
  return world;
}

World MakeFjord(const FjordOptions& o, uint64_t seed) {
  Validate(o);
  constexpr double kMargin = 10;  // metres of seabed before and after the transect
  World world;
  world.name = "fjord";
  Scene& scene = world.scene;
  scene.set_texture_seed(Hash64(seed ^ 0xf102d));
  scene.set_ambient(o.ambient);

  const double x0 = -kMargin, y0 = -0.5 * o.width;
  const int nx = static_cast<int>(std::ceil((o.length + 2 * kMargin) / o.cell));
  const int ny = static_cast<int>(std::ceil(o.width / o.cell));
  const uint64_t relief_seed = Hash64(seed ^ 0x5eabed);
  const Material fine{Region::kSeabed, 0.5, 1.0, 0.8, 0.2, 0.0};
  auto height = [&](double x, double y) {
    const double swell = 0.6 * std::sin(2 * kPi * x / 9 + 0.7) * std::cos(2 * kPi * y / 13) +
                         0.3 * std::sin(2 * kPi * (0.6 * x + 0.8 * y) / 4.1 + 1.3) +
                         0.1 * std::sin(2 * kPi * (-0.3 * x + y) / 1.7);
    // Albedo() as a noise source: fine relief in [−0.5, 0.5] that the seed changes.
    const double bumps = Albedo(fine, Eigen::Vector3d(x, y, 0), 0, relief_seed) - 0.5;
    return -o.depth + 0.04 * y + o.relief * (swell + 0.5 * bumps);
  };
  std::vector<float> heights(static_cast<std::size_t>(nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) heights[j * (nx + 1) + i] = static_cast<float>(height(x0 + i * o.cell, y0 + j * o.cell));
  auto seabed = std::make_shared<Heightfield>(x0, y0, o.cell, nx, ny, std::move(heights));
  scene.Add(seabed, {Region::kSeabed, 0.35, 0.8, 0.8, 0.005, 0.4});
  world.water = Eigen::AlignedBox3d(Eigen::Vector3d(x0, y0, -o.depth - 10), Eigen::Vector3d(x0 + nx * o.cell, y0 + ny * o.cell, 0));

  const Material pillar{Region::kPillar, 0.5, 0.6, 0.3, 0.005, 0.5};
  const int per_row = (o.pillars + 1) / 2;
  for (int k = 0; k < o.pillars; ++k) {
    const int row = k % 2, index = k / 2;
    const double x = per_row > 1 ? o.length * (0.15 + 0.7 * index / (per_row - 1)) : 0.5 * o.length;
    const double y = row == 0 ? -2.5 : 2.5;
    const double bottom = seabed->HeightAt(x, y) - 1.0, top = 0.5;  // from inside the seabed to above the water
    scene.Add(std::make_shared<Cylinder>(Eigen::Vector3d(x, y, 0.5 * (bottom + top)), Eigen::Vector3d::UnitZ(), 0.25,
                                         0.5 * (top - bottom)),
              pillar);
  }
  const Material rock{Region::kRock, 0.3, 0.7, 0.25, 0.005, 0.3};
  const uint64_t rock_seed = Hash64(seed ^ 0x70c5);
  for (int k = 0, tries = 0; k < o.rocks && tries < 100 * o.rocks + 100; ++tries) {
    const double x = o.length * (0.05 + 0.9 * Uniform(rock_seed, 3 * tries));
    const double y = -4 + 8 * Uniform(rock_seed, 3 * tries + 1);
    const double r = 0.2 + 0.5 * Uniform(rock_seed, 3 * tries + 2);
    if (std::abs(std::abs(y) - 2.5) < r + 0.4) continue;  // clear of the pillar rows
    scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(x, y, seabed->HeightAt(x, y) + 0.3 * r), r), rock);
    ++k;
  }
  return world;
}

Mesh WorldMesh(const World& world, double resolution) { return GroundTruthMesh(world.scene, resolution, world.water); }

}  // namespace confmap::sim
