// A heightfield surface (a seabed): heights on a regular grid, each cell split into two triangles,
// solid below. Ray casting walks the grid cells the ray crosses (2-D DDA), so the rendered depth
// and the ground-truth mesh are the same triangles. Does not own: how heights are generated
// (worlds.cc) or what the seabed looks like (material.h).
#pragma once

#include <vector>

#include "confmap/sim/scene.h"

namespace confmap::sim {

class Heightfield : public Shape {
 public:
  // heights[j * (nx + 1) + i] is the height at (x0 + i·cell, y0 + j·cell), for i ≤ nx, j ≤ ny.
  Heightfield(double x0, double y0, double cell, int nx, int ny, std::vector<float> heights);

  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  // Exact distance to the triangles within the grid; the sign says above (+) or below (−) the
  // surface. Outside the grid's footprint: distance to the grid's triangles, signed by the height
  // at the nearest border point.
  double SignedDistance(const Eigen::Vector3d& p) const override;
  bool Inside(const Eigen::Vector3d& p, double margin) const override;
  void Triangulate(double resolution, Mesh& mesh) const override;

  // Height of the triangulated surface at (x, y), clamped to the grid's footprint.
  double HeightAt(double x, double y) const;

 private:
  float H(int i, int j) const { return heights_[static_cast<std::size_t>(j) * (nx_ + 1) + i]; }
  Eigen::Vector3d Vertex(int i, int j) const { return {x0_ + i * cell_, y0_ + j * cell_, H(i, j)}; }
  // Nearest hit with one of cell (i, j)'s triangles, t in (t_min, t_max].
  bool IntersectCell(int i, int j, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                     Hit& hit) const;

  double x0_, y0_, cell_;
  int nx_, ny_;
  std::vector<float> heights_;
  std::vector<float> cell_min_, cell_max_;  // height range of every cell
  float min_height_ = 0, max_height_ = 0;
};

}  // namespace confmap::sim
