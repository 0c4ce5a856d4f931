#include "confmap/mesh/voxel_confidence.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <tuple>
#include <vector>

#include <Eigen/Eigenvalues>

namespace confmap {
namespace {

// Fewer neighbours than this fit no plane worth trusting; the voxel then reports consistency.
constexpr int kMinNeighbours = 6;
// Neighbourhoods are gathered per cube of this many voxels a side, from it and its 26 neighbours,
// into a dense window: a radius up to this many voxels.
constexpr int kCell = 16;

using CellKey = std::tuple<int64_t, int64_t, int64_t>;

CellKey CellOf(const GlobalVoxelIndex& v) { return {FloorDiv(v.x, kCell), FloorDiv(v.y, kCell), FloorDiv(v.z, kCell)}; }

// For each of `voxels`, the indices into `voxels` of those within `radius` voxels of it, itself
// included.
std::vector<std::vector<int>> FindNeighbourhoods(const std::vector<GlobalVoxelIndex>& voxels, float radius) {
  const int r = static_cast<int>(std::ceil(radius));
  const int side = kCell + 2 * r;
  // The ball as rows along x: the window offset of each row's centre and its half width.
  std::vector<std::pair<int64_t, int>> rows;
  for (int dz = -r; dz <= r; ++dz)
    for (int dy = -r; dy <= r; ++dy) {
      const float left = radius * radius - float(dy * dy + dz * dz);
      if (left >= 0) rows.push_back({(int64_t{dz} * side + dy) * side, static_cast<int>(std::floor(std::sqrt(left)))});
    }
  std::map<CellKey, std::vector<int>> cells;
  for (int i = 0; i < static_cast<int>(voxels.size()); ++i) cells[CellOf(voxels[i])].push_back(i);
  std::vector<int> window(static_cast<std::size_t>(side) * side * side, -1);
  std::vector<std::size_t> written;
  std::vector<std::vector<int>> lists(voxels.size());
  for (const auto& [cell, members] : cells) {
    const auto [cx, cy, cz] = cell;
    const int64_t ox = cx * kCell - r, oy = cy * kCell - r, oz = cz * kCell - r;
    auto slot = [&](const GlobalVoxelIndex& v) { return ((v.z - oz) * side + (v.y - oy)) * side + (v.x - ox); };
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = cells.find({cx + dx, cy + dy, cz + dz});
          if (it == cells.end()) continue;
          for (int j : it->second) {
            const GlobalVoxelIndex& v = voxels[j];
            if (v.x < ox || v.y < oy || v.z < oz || v.x >= ox + side || v.y >= oy + side || v.z >= oz + side) continue;
            window[slot(v)] = j;
            written.push_back(slot(v));
          }
        }
    // A member lies at least r inside the window on every side, so its ball does too.
    for (int i : members) {
      const int* centre = window.data() + slot(voxels[i]);
      for (const auto& [row, half] : rows)
        for (int dx = -half; dx <= half; ++dx)
          if (const int j = centre[row + dx]; j >= 0) lists[i].push_back(j);
    }
    for (std::size_t s : written) window[s] = -1;
    written.clear();
  }
  return lists;
}

// The unit normal of the plane through `points` (the direction of their least spread), and their
// centroid.
std::pair<Eigen::Vector3d, Eigen::Vector3d> FitPlane(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(scatter);  // closed form: a 3 × 3 in double needs no iterations
  return {eig.eigenvectors().col(0), mean};
}

// dΦ/dx at `v` from the observed voxels either side (one side where the other is unobserved).
Eigen::Vector3d DistanceGradient(const TsdfLayer& layer, const GlobalVoxelIndex& v, float distance) {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    GlobalVoxelIndex plus = v, minus = v;
    (a == 0 ? plus.x : a == 1 ? plus.y : plus.z) += 1;
    (a == 0 ? minus.x : a == 1 ? minus.y : minus.z) -= 1;
    const TsdfVoxel* p = layer.FindVoxel(plus);
    const TsdfVoxel* m = layer.FindVoxel(minus);
    const bool has_p = p && p->weight > 0, has_m = m && m->weight > 0;
    g[a] = has_p && has_m ? 0.5 * (p->distance - m->distance)
           : has_p        ? p->distance - distance
           : has_m        ? distance - m->distance
                          : 0.0;
  }
  return g;
}

// What the neighbours say of voxel i's surface: its offset from their plane, the plane's misfit
// (mean squared residual of their surface points) and the neighbours' mean SE².
struct NeighbourPlane {
  bool valid = false;
  double offset = 0, misfit2 = 0, neighbour_se2 = 0;
  int count = 0;
};

// The surface voxels asked about, their neighbourhoods and which of them a plane may be made of.
struct SurfaceNeighbourhoods {
  const TsdfLayer& layer;
  const std::vector<GlobalVoxelIndex>& voxels;
  const VoxelConfidenceOptions& o;
  std::vector<const TsdfVoxel*> voxel;
  std::vector<char> member;
  std::vector<std::vector<int>> neighbours;  // FindNeighbourhoods

  SurfaceNeighbourhoods(const TsdfLayer& l, const std::vector<GlobalVoxelIndex>& v, const VoxelConfidenceOptions& opt)
      : layer(l), voxels(v), o(opt), voxel(v.size()), member(v.size(), 0) {
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      voxel[i] = layer.FindVoxel(voxels[i]);
      member[i] = voxel[i] && IsNeighbourhoodVoxel(*voxel[i], o);
    }
  }

  // Each voxel's surface point, c − Φ·n, with n the normal of its neighbours' centres turned along
  // the TSDF's gradient (towards free space); nullopt where the two do not say which way is out.
  std::vector<std::optional<Eigen::Vector3d>> SurfacePoints() const {
    const GridGeometry& g = layer.geometry();
    std::vector<std::optional<Eigen::Vector3d>> surface(voxels.size());
    std::vector<Eigen::Vector3d> points;
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      if (!voxel[i]) continue;
      points.clear();
      for (const int j : neighbours[i])
        if (member[j] || j == static_cast<int>(i)) points.push_back(g.VoxelCenter(voxels[j]).cast<double>());
      if (static_cast<int>(points.size()) < kMinNeighbours) continue;
      Eigen::Vector3d n = FitPlane(points).first;
      const double along = n.dot(DistanceGradient(layer, voxels[i], voxel[i]->distance));
      if (along == 0) continue;
      if (along < 0) n = -n;
      surface[i] = g.VoxelCenter(voxels[i]).cast<double>() - double(voxel[i]->distance) * n;
    }
    return surface;
  }

  // Each voxel's plane of its neighbours' surface points.
  std::vector<NeighbourPlane> Planes(const std::vector<std::optional<Eigen::Vector3d>>& surface) const {
    const float mu = layer.geometry().voxel_size();
    std::vector<NeighbourPlane> plane(voxels.size());
    std::vector<Eigen::Vector3d> points;
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      if (!surface[i]) continue;
      points.clear();
      double se2 = 0;
      for (const int j : neighbours[i])
        if (surface[j] && member[j]) {
          points.push_back(*surface[j]);
          se2 += DistanceStandardError2(*voxel[j], o, mu);
        }
      if (static_cast<int>(points.size()) < kMinNeighbours) continue;
      const auto [q, mean] = FitPlane(points);
      NeighbourPlane& p = plane[i];
      for (const auto& s : points) p.misfit2 += std::pow((s - mean).dot(q), 2);
      p.count = static_cast<int>(points.size());
      p.misfit2 /= p.count;
      p.neighbour_se2 = se2 / p.count;
      p.offset = (*surface[i] - mean).dot(q);
      p.valid = true;
    }
    return plane;
  }
};

}  // namespace

std::vector<float> ReportedConfidences(const TsdfLayer& layer, const std::vector<GlobalVoxelIndex>& voxels,
                                       const VoxelConfidenceOptions& o) {
  const float mu = layer.geometry().voxel_size();
  SurfaceNeighbourhoods s(layer, voxels, o);
  std::vector<float> out(voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) out[i] = s.voxel[i] ? ReportedConfidence(*s.voxel[i], o, mu) : 0.0f;
  if (o.mode != VoxelConfidenceMode::kNeighbourhood) return out;

  s.neighbours = FindNeighbourhoods(voxels, o.neighbourhood_voxels);
  const std::vector<NeighbourPlane> plane = s.Planes(s.SurfacePoints());
  const double scale2 = std::pow(double(o.spread_voxels) * mu, 2);
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const NeighbourPlane& p = plane[i];
    const TsdfVoxel* v = s.voxel[i];
    if (!p.valid || std::isnan(v->distance_variance) || v->observations == 0) continue;
    // Two estimates of the surface at the voxel: its own mean, of variance SE², and the plane, of
    // variance τ² = its misfit beyond the neighbours' own noise plus that noise over their number.
    // The expected squared error of Φ given both: the posterior mean's offset² plus its variance.
    const double se2 = DistanceStandardError2(*v, o, mu);
    const double tau2 = std::max(p.misfit2 - p.neighbour_se2, 0.0) + p.neighbour_se2 / p.count;
    const double sum = se2 + tau2;
    const double error2 = sum > 0 ? std::pow(p.offset * se2 / sum, 2) + se2 * tau2 / sum : 0.0;
    out[i] = static_cast<float>(v->confidence / (1.0 + error2 / scale2));
  }
  return out;
}

}  // namespace confmap
