// The two simulated worlds. Owns: the layout of the `tank` (an open-top test tank like a
// marine-cybernetics lab's, textured walls and floor, a dark texture-poor floor patch, pipes, boxes
// and spheres) and of the `fjord` (an uneven, texture-rich seabed with pier pillars and rocks a few
// metres down), their materials and ambient light. Does not own: shapes (scene.h), trajectories.
#pragma once

#include <cstdint>
#include <string>

#include "confmap/core/options.h"
#include "confmap/sim/scene.h"

namespace confmap::sim {

// World frame: x along the tank, y across, z up; the floor at z = 0, the water surface at z = depth.
struct TankOptions {
  double length = 40.0;        // metres, along x
  double width = 6.45;         // metres, along y
  double depth = 1.5;          // metres of water: the walls' height above the floor
  bool objects = true;         // pipes, boxes and spheres along the walls
  bool dark_patch = true;      // the dark, texture-poor floor patch
  double patch_start = 0.35;   // where the patch begins along x, as a share of the length
  double patch_length = 4.0;   // metres along x
  double patch_width = 1.6;    // metres across, from the y = 0 wall
  double ambient = 0.02;       // lab light from above, exposure units
};

template <class V>
void VisitFields(V& v, TankOptions& o) {
  v("length", o.length);
  v("width", o.width);
  v("depth", o.depth);
  v("objects", o.objects);
  v("dark_patch", o.dark_patch);
  v("patch_start", o.patch_start);
  v("patch_length", o.patch_length);
  v("patch_width", o.patch_width);
  v("ambient", o.ambient);
}

// World frame: x along the transect, y across (the shore rises towards +y), z up; the water
// surface at z = 0.
struct FjordOptions {
  double length = 40.0;   // metres of seabed along x beyond the 10 m margins at either end
  double width = 24.0;    // metres across
  double depth = 6.0;     // metres: mean seabed depth below the surface
  double relief = 0.6;    // metres: amplitude of the seabed's undulations
  double cell = 0.1;      // metres: seabed heightfield spacing
  int pillars = 8;        // pier pillars, in two rows 2.5 m either side of the transect
  int rocks = 14;         // rocks, partly buried in the seabed
  double ambient = 0.8;   // daylight from above at the seabed, exposure units
};

template <class V>
void VisitFields(V& v, FjordOptions& o) {
  v("length", o.length);
  v("width", o.width);
  v("depth", o.depth);
  v("relief", o.relief);
  v("cell", o.cell);
  v("pillars", o.pillars);
  v("rocks", o.rocks);
  v("ambient", o.ambient);
}

void Validate(const TankOptions& options, const std::string& prefix = "tank");
void Validate(const FjordOptions& options, const std::string& prefix = "fjord");

struct World {
  std::string name;            // "tank" or "fjord"
  Scene scene;
  Eigen::AlignedBox3d water;   // the water body: ground-truth faces outside it are dropped
};

// `seed` picks the textures (and the fjord's rocks and fine relief); the layout is otherwise fixed.
World MakeTank(const TankOptions& options, uint64_t seed);
World MakeFjord(const FjordOptions& options, uint64_t seed);

// The ground-truth mesh of a world: GroundTruthMesh of its scene, kept to its water body.
Mesh WorldMesh(const World& world, double resolution = 0.1);

}  // namespace confmap::sim
