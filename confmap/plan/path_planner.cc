#include "confmap/plan/path_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

#include "confmap/core/error.h"

namespace confmap {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

struct Node {
  float cost = kInfinity;  // metres from the start along the lattice
  GlobalVoxelIndex parent;
  bool has_parent = false, closed = false;
};

struct Open {
  float priority;
  GlobalVoxelIndex voxel;
  bool operator>(const Open& o) const { return priority > o.priority; }
};

}  // namespace

// The lattice node (every `stride` voxels from `anchor`) nearest voxel v.
GlobalVoxelIndex Snap(const GlobalVoxelIndex& anchor, int stride, const GlobalVoxelIndex& v) {
  auto snap = [&](int64_t a, int64_t x) {
    const double steps = std::round(static_cast<double>(x - a) / stride);
    return a + static_cast<int64_t>(steps) * stride;
  };
  return {snap(anchor.x, v.x), snap(anchor.y, v.y), snap(anchor.z, v.z)};
}

namespace {

float PathLength(const std::vector<Eigen::Vector3f>& points) {
  float length = 0;
  for (std::size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

}  // namespace

void PathPlannerOptions::Validate(const std::string& context) const {
  if (!(robot_radius >= 0 && std::isfinite(robot_radius)))
    Fail("{}.robot_radius: must be a finite distance of at least 0 m, got {}", context, robot_radius);
  if (!(check_step >= 0 && std::isfinite(check_step)))
    Fail("{}.check_step: must be 0 (a quarter voxel) or positive metres, got {}", context, check_step);
  if (max_expansions < 1) Fail("{}.max_expansions: must be at least 1, got {}", context, max_expansions);
  if (lattice_stride < 1 || lattice_stride > 8)
    Fail("{}.lattice_stride: must be in [1, 8] voxels, got {}", context, lattice_stride);
  if (!(min_z < max_z)) Fail("{}.min_z, max_z: must be an increasing range, got {} and {}", context, min_z, max_z);
}

PathPlanner::PathPlanner(const EsdfLayer& esdf, const PathPlannerOptions& options)
    : esdf_(esdf), options_(options) {
  options_.Validate("planner.path");
  const float voxel = esdf_.geometry().voxel_size();
  check_step_ = options_.check_step > 0 ? std::min(options_.check_step, voxel) : 0.25f * voxel;
}

float PathPlanner::Clearance(const Eigen::Vector3f& p) const {
  if (p.z() < options_.min_z || p.z() > options_.max_z) return -kInfinity;
  const GridGeometry& g = esdf_.geometry();
  const GlobalVoxelIndex v = g.VoxelOf(p);
  const EsdfVoxel* voxel = esdf_.FindVoxel(v);
  if (!voxel || !voxel->observed()) return options_.unknown_is_free ? kInfinity : -kInfinity;
  // The field changes by at most the distance moved: from the voxel centre to p.
  return voxel->distance - (p - g.VoxelCenter(v)).norm();
}

float PathPlanner::ClearanceNear(const Eigen::Vector3f& p, const Eigen::Vector3f* here) const {
  const float c = Clearance(p);
  if (!here || (p - *here).norm() > 2.0f * options_.robot_radius) return c;
  if (c == -kInfinity) return options_.robot_radius;  // the camera's blind spot around the robot
  // Where the robot sits nearer a surface than robot_radius (one the map found beside it), or in a
  // pocket of just enough clearance with every neighbour a little short of it, it may leave by
  // points no nearer than it is now, nor than 0.75 robot_radius, instead of being stuck.
  const float at_here = Clearance(*here), floor = 0.75f * options_.robot_radius;
  const float enough = at_here == -kInfinity ? floor : std::min(at_here, floor);
  if (c > 0.0f && c < options_.robot_radius && c >= enough) return options_.robot_radius;
  return c;
}

bool PathPlanner::SegmentFree(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float* min_clearance,
                              const Eigen::Vector3f* here) const {
  const float length = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / check_step_)));
  float least = kInfinity;
  for (int i = 0; i <= steps; ++i) {
    const float c = ClearanceNear(a + (b - a) * (static_cast<float>(i) / steps), here);
    least = std::min(least, c);
    if (c < options_.robot_radius) {
      if (min_clearance) *min_clearance = least;
      return false;
    }
  }
  if (min_clearance) *min_clearance = least;
  return true;
}

struct PathPlanner::Search {
  std::unordered_map<GlobalVoxelIndex, Node, GlobalVoxelIndexHash> nodes;
  int64_t expansions = 0;
  bool reached = false;
};

void PathPlanner::Explore(const Eigen::Vector3f& start, const Eigen::Vector3f* goal, float max_cost, Search& s) const {
  const GridGeometry& g = esdf_.geometry();
  const int k = options_.lattice_stride;
  const GlobalVoxelIndex first = g.VoxelOf(start);
  const GlobalVoxelIndex last = goal ? Snap(first, k, g.VoxelOf(*goal)) : first;
  std::priority_queue<Open, std::vector<Open>, std::greater<Open>> open;
  auto heuristic = [&](const GlobalVoxelIndex& v) { return goal ? (g.VoxelCenter(v) - *goal).norm() : 0.0f; };
  // The start connects to its own voxel's centre only if that short segment is free.
  if (!SegmentFree(start, g.VoxelCenter(first), nullptr, &start)) return;
  s.nodes[first].cost = (g.VoxelCenter(first) - start).norm();
  open.push({s.nodes[first].cost + heuristic(first), first});
  while (!open.empty() && s.expansions < options_.max_expansions) {
    const GlobalVoxelIndex v = open.top().voxel;
    open.pop();
    Node& node = s.nodes[v];
    if (node.closed) continue;
    node.closed = true;
    ++s.expansions;
    if (goal && v == last && SegmentFree(g.VoxelCenter(v), *goal, nullptr, &start)) {
      s.reached = true;
      return;
    }
    const Eigen::Vector3f here = g.VoxelCenter(v);
    const float here_clearance = ClearanceNear(here, &start);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          const GlobalVoxelIndex n{v.x + k * dx, v.y + k * dy, v.z + k * dz};
          const Eigen::Vector3f there = g.VoxelCenter(n);
          const float step = (there - here).norm();
          const float cost = s.nodes[v].cost + step;
          if (cost > max_cost) continue;
          Node& next = s.nodes[n];
          if (next.closed || cost >= next.cost || !LatticeEdgeFree(here, here_clearance, there, step, start)) continue;
          next.cost = cost;
          next.parent = v;
          next.has_parent = true;
          open.push({cost + heuristic(n), n});
        }
  }
}

float PathPlanner::Reach::At(const GridGeometry& grid, const Eigen::Vector3f& p) const {
  const auto it = cost.find(Snap(anchor, stride, grid.VoxelOf(p)));
  return it == cost.end() ? std::numeric_limits<float>::quiet_NaN() : it->second;
}

PathPlanner::Reach PathPlanner::Distances(const Eigen::Vector3f& start, float max_cost) const {
  Reach out;
  out.anchor = esdf_.geometry().VoxelOf(start);
  out.stride = options_.lattice_stride;
  if (ClearanceNear(start, &start) < options_.robot_radius) return out;
  Search s;
  Explore(start, nullptr, max_cost, s);
  for (const auto& [v, node] : s.nodes)
    if (node.closed) out.cost.emplace(v, node.cost);
  return out;
}

PlannedPath PathPlanner::Plan(const Eigen::Vector3f& start, const Eigen::Vector3f& goal) const {
  PlannedPath out;
  if (ClearanceNear(start, &start) < options_.robot_radius || Clearance(goal) < options_.robot_radius) return out;
  const GridGeometry& g = esdf_.geometry();
  // The lattice node the search ends at (Explore's), which the goal's own voxel is only one time
  // in stride³.
  const GlobalVoxelIndex last = Snap(g.VoxelOf(start), options_.lattice_stride, g.VoxelOf(goal));
  Search search;
  Explore(start, &goal, kInfinity, search);
  out.expansions = search.expansions;
  auto& nodes = search.nodes;
  const bool reached = search.reached;
  if (!reached) return out;
  std::vector<Eigen::Vector3f> lattice = {goal};
  for (GlobalVoxelIndex v = last;; v = nodes[v].parent) {
    lattice.push_back(g.VoxelCenter(v));
    if (!nodes[v].has_parent) break;
  }
  lattice.push_back(start);
  std::reverse(lattice.begin(), lattice.end());
  out.points = Shortcut(lattice, start);
  out.found = true;
  out.length = PathLength(out.points);
  out.min_clearance = kInfinity;
  for (std::size_t i = 1; i < out.points.size(); ++i) {
    float least = kInfinity;
    SegmentFree(out.points[i - 1], out.points[i], &least, &start);
    out.min_clearance = std::min(out.min_clearance, least);
  }
  return out;
}

bool PathPlanner::LatticeEdgeFree(const Eigen::Vector3f& a, float a_clearance, const Eigen::Vector3f& b,
                                  float length, const Eigen::Vector3f& here) const {
  const float b_clearance = ClearanceNear(b, &here);
  if (std::min(a_clearance, b_clearance) < options_.robot_radius) return false;
  // No point of the edge is farther than half its length from an end: ends with that much to
  // spare clear the whole edge without stepping along it.
  if (std::min(a_clearance, b_clearance) - 0.5f * length >= options_.robot_radius) return true;
  return SegmentFree(a, b, nullptr, &here);
}

std::vector<Eigen::Vector3f> PathPlanner::Shortcut(const std::vector<Eigen::Vector3f>& points,
                                                   const Eigen::Vector3f& here) const {
  // From each kept point, the farthest later point that a free straight segment reaches.
  std::vector<Eigen::Vector3f> out = {points.front()};
  std::size_t i = 0;
  while (i + 1 < points.size()) {
    std::size_t j = points.size() - 1;
    while (j > i + 1 && !SegmentFree(points[i], points[j], nullptr, &here)) --j;
    out.push_back(points[j]);
    i = j;
  }
  return out;
}

}  // namespace confmap
