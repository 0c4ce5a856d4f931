// The map origin: the world position (metres, double) of a map's own (0, 0, 0). Voxels are
// indexed and stored in float relative to it, so a map far from the world origin (a survey in
// UTM coordinates, 30 km out) keeps its millimetres and its block indices stay in range.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace confmap {

struct MapOrigin {
  double x = 0, y = 0, z = 0;

  Eigen::Vector3d vector() const { return {x, y, z}; }
  static MapOrigin From(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
  bool finite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }
  friend bool operator==(const MapOrigin& a, const MapOrigin& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
  friend bool operator!=(const MapOrigin& a, const MapOrigin& b) { return !(a == b); }
};

template <class V>
void VisitFields(V& v, MapOrigin& o) {
  v("x", o.x);
  v("y", o.y);
  v("z", o.z);
}

// A first camera within this of the world origin leaves the map origin at zero, so that maps of
// ordinary extent keep world coordinates in their outputs.
inline constexpr double kFarFromWorldOrigin = 1000.0;  // metres

// The origin a map takes from its first camera position: zero within kFarFromWorldOrigin of the
// world origin, else that position rounded to whole blocks, so that the grids of two maps of one
// site differ by whole blocks and can be merged.
inline MapOrigin OriginForFirstCamera(const Eigen::Vector3d& position, double block_size) {
  if (position.cwiseAbs().maxCoeff() <= kFarFromWorldOrigin) return {};
  return MapOrigin::From((position / block_size).array().round().matrix() * block_size);
}

}  // namespace confmap
