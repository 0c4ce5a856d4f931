// Paths through free space on an ESDF, for a robot that must keep a clearance from every surface.
// Owns: the clearance test (conservative: the nearest voxel centre's distance less how far the
// point lies from that centre, as a distance field changes by at most the distance moved),
// segment checks at sub-voxel steps, A* over the voxel lattice (26 neighbours) and shortcut
// smoothing. Does not own: the field (esdf/) or where to go (view_planner.h).
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "confmap/core/options.h"
#include "confmap/esdf/esdf_layer.h"

namespace confmap {

struct PathPlannerOptions {
  float robot_radius = 0.3f;       // metres: every point of a path keeps at least this from surfaces
  float check_step = 0.0f;         // metres between clearance checks along a segment; 0 = a quarter voxel
  bool unknown_is_free = false;    // unobserved space is an obstacle unless true
  int64_t max_expansions = 2000000;  // A* gives up (no path) after this many lattice nodes
  int lattice_stride = 2;          // voxels between lattice nodes: 2 searches 8× fewer nodes than 1
  // The robot's allowed heights (world z, metres): an ROV stays below the water's surface, which
  // no stereo camera sees as a surface. Outside them nothing is clear.
  float min_z = -1e9f, max_z = 1e9f;

  // Throws confmap::Error naming `context`.field when a value is out of range.
  void Validate(const std::string& context) const;
};

template <class V>
void VisitFields(V& v, PathPlannerOptions& o) {
  v("robot_radius", o.robot_radius);
  v("check_step", o.check_step);
  v("unknown_is_free", o.unknown_is_free);
  v("max_expansions", o.max_expansions);
  v("lattice_stride", o.lattice_stride);
  v("min_z", o.min_z);
  v("max_z", o.max_z);
}

struct PlannedPath {
  bool found = false;
  std::vector<Eigen::Vector3f> points;  // start … goal, each segment checked free
  float length = 0;                     // metres
  float min_clearance = 0;              // metres: the least clearance met along the path
  int64_t expansions = 0;               // lattice nodes A* expanded
};

// The lattice node (every `stride` voxels from `anchor`) nearest voxel v.
GlobalVoxelIndex Snap(const GlobalVoxelIndex& anchor, int stride, const GlobalVoxelIndex& v);

class PathPlanner {
 public:
  // Keeps a reference to `esdf`: it must outlive the planner and not change while it plans.
  PathPlanner(const EsdfLayer& esdf, const PathPlannerOptions& options);

  // A lower bound on the distance from `p` to the nearest surface the ESDF knows, metres; −∞ in
  // unobserved space (+∞ where unknown_is_free) and outside [min_z, max_z], and inside obstacles
  // the (negative) distance.
  float Clearance(const Eigen::Vector3f& p) const;

  // True when every point of the segment a–b keeps robot_radius (checked every check_step, and at b).
  // `here` (if given) is where the robot is: see Plan.
  bool SegmentFree(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float* min_clearance = nullptr,
                   const Eigen::Vector3f* here = nullptr) const;

  // The shortest lattice path from start to goal, then shortcut; not found when either end lacks
  // the clearance, no path exists within the observed free space, or max_expansions runs out.
  // The robot is at `start`, so within twice robot_radius of it unobserved space counts as just
  // clear enough (a stereo camera sees nothing nearer than its minimum range), and so do points
  // no nearer a surface than the start, nor than 0.75 robot_radius (a surface the map found beside
  // the robot, a pocket of just enough clearance): it can leave where it sits, but not plan
  // through unknown space or with less clearance beyond that.
  PlannedPath Plan(const Eigen::Vector3f& start, const Eigen::Vector3f& goal) const;

  // Where paths from a start reach: the lattice nodes (every lattice_stride voxels from the
  // start's voxel) and their path lengths, metres.
  struct Reach {
    GlobalVoxelIndex anchor;
    int stride = 1;
    std::unordered_map<GlobalVoxelIndex, float, GlobalVoxelIndexHash> cost;
    // The path length to the lattice node nearest `p`; NaN when no path reaches it.
    float At(const GridGeometry& grid, const Eigen::Vector3f& p) const;
  };

  // Every lattice node reachable from `start` within max_cost, by the same search as Plan without
  // a goal: which places a path reaches, and how far.
  Reach Distances(const Eigen::Vector3f& start, float max_cost) const;

  const PathPlannerOptions& options() const { return options_; }

 private:
  struct Search;
  void Explore(const Eigen::Vector3f& start, const Eigen::Vector3f* goal, float max_cost, Search& search) const;
  std::vector<Eigen::Vector3f> Shortcut(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& here) const;
  bool LatticeEdgeFree(const Eigen::Vector3f& a, float a_clearance, const Eigen::Vector3f& b, float length,
                       const Eigen::Vector3f& here) const;
  float ClearanceNear(const Eigen::Vector3f& p, const Eigen::Vector3f* here) const;

  const EsdfLayer& esdf_;
  PathPlannerOptions options_;
  float check_step_;
};

}  // namespace confmap
