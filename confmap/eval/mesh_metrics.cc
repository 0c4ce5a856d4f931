#include "confmap/eval/mesh_metrics.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>

#include "confmap/core/error.h"

namespace confmap {
namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3f ClosestOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                  const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Bounds on the work one evaluation may ask for (minutes and gigabytes beyond them).
constexpr double kMaxGridCells = 50e6;
constexpr double kMaxSurfaceSamples = 50e6;

}  // namespace

MeshDistance::MeshDistance(const Mesh& mesh, double max_distance, double cell)
    : mesh_(mesh), max_distance_(max_distance), cell_(static_cast<float>(cell > 0 ? cell : std::max(0.05, max_distance))) {
  if (!(max_distance > 0)) Fail("mesh distance: max_distance must be positive");
  // The grid files each triangle under every cell of its bounding box: count them before filling
  // it, so a 1 km triangle or a tiny cell is refused instead of hashing for minutes.
  double cells = 0;
  for (const auto& tri : mesh.triangles) {
    Eigen::Vector3f lo = mesh.vertices[tri[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[tri[k]]);
      hi = hi.cwiseMax(mesh.vertices[tri[k]]);
    }
    if (!lo.allFinite() || !hi.allFinite()) Fail("mesh distance: a triangle has a vertex that is not finite");
    const Eigen::Array3d span = ((hi - lo).cast<double>() / cell_).array().floor() + 2.0;
    cells += span.prod();
  }
  if (cells > kMaxGridCells)
    Fail("mesh distance: the triangles span {:.3g} grid cells of {} m, more than {:.0f} million (triangles of "
         "hundreds of metres, or a tolerance far below the mesh's scale)", cells, cell_, kMaxGridCells / 1e6);
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const auto& tri = mesh.triangles[t];
    Eigen::Vector3f lo = mesh.vertices[tri[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[tri[k]]);
      hi = hi.cwiseMax(mesh.vertices[tri[k]]);
    }
    const Eigen::Vector3i c0 = CellOf(lo), c1 = CellOf(hi);
    for (int z = c0.z(); z <= c1.z(); ++z)
      for (int y = c0.y(); y <= c1.y(); ++y)
        for (int x = c0.x(); x <= c1.x(); ++x) cells_[{x, y, z}].push_back(t);
  }
}

Eigen::Vector3i MeshDistance::CellOf(const Eigen::Vector3f& p) const {
  return (p / cell_).array().floor().cast<int>();
}

double MeshDistance::Distance(const Eigen::Vector3f& p) const {
  // Visit shells of cells at growing Chebyshev radius r; once the best distance found is within
  // r cells, nothing farther out can beat it.
  const int reach = static_cast<int>(std::ceil(max_distance_ / cell_));
  const Eigen::Vector3i c = CellOf(p);
  float best2 = static_cast<float>(max_distance_ * max_distance_);
  bool found = false;
  auto visit = [&](const Eigen::Vector3i& cell) {
    auto it = cells_.find(cell);
    if (it == cells_.end()) return;
    for (int t : it->second) {
      const auto& tri = mesh_.triangles[t];
      const Eigen::Vector3f q = ClosestOnTriangle(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]], mesh_.vertices[tri[2]]);
      const float d2 = (q - p).squaredNorm();
      if (d2 < best2) best2 = d2, found = true;
    }
  };
  for (int r = 0; r <= reach; ++r) {
    for (int z = -r; z <= r; ++z)
      for (int y = -r; y <= r; ++y)
        for (int x = -r; x <= r; ++x)
          if (std::max({std::abs(x), std::abs(y), std::abs(z)}) == r) visit(c + Eigen::Vector3i(x, y, z));
    if (best2 <= (r * cell_) * (r * cell_)) break;
  }
  return found ? std::min<double>(std::sqrt(best2), max_distance_) : max_distance_;
}

std::vector<Eigen::Vector3f> SampleSurface(const Mesh& mesh, double spacing) {
  if (!(spacing > 0)) Fail("sample_spacing: must be positive, got {}", spacing);
  double area = 0;
  for (const auto& t : mesh.triangles)
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
  const double count = area / (spacing * spacing);
  if (!(count <= kMaxSurfaceSamples))
    Fail("sample_spacing: {} m over {:.4g} m² of ground truth is {:.3g} samples, more than {:.0f} million; use a "
         "coarser --sample-spacing", spacing, area, count, kMaxSurfaceSamples / 1e6);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> samples;
  double carry = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    carry += 0.5 * (b - a).cross(c - a).norm() / (spacing * spacing);
    for (; carry >= 1.0; carry -= 1.0) {
      float u = unit(rng), v = unit(rng);
      if (u + v > 1) u = 1 - u, v = 1 - v;
      samples.push_back(a + u * (b - a) + v * (c - a));
    }
  }
  return samples;
}

MeshAccuracy EvaluateMesh(const Mesh& mesh, const Mesh& truth, double tolerance, double spacing) {
  if (!(tolerance > 0 && tolerance <= kMaxEvaluationDistance))
    Fail("tolerance: expected more than 0 and at most {} m (distances are measured up to it), got {}",
         kMaxEvaluationDistance, tolerance);
  if (!(spacing > 0 && std::isfinite(spacing))) Fail("sample spacing: expected a positive number of metres, got {}", spacing);
  MeshAccuracy out;
  out.tolerance = tolerance;
  out.vertices = mesh.vertices.size();
  if (mesh.vertices.empty() || truth.triangles.empty()) return out;
  Mesh moved;  // the truth in the mesh's frame, where their origins differ
  if (truth.origin != mesh.origin) {
    moved = truth;
    MoveOrigin(moved, mesh.origin);
  }
  const Mesh& t = truth.origin != mesh.origin ? moved : truth;
  const MeshDistance to_truth(t, kMaxEvaluationDistance, 0.1);
  std::vector<double> d;
  d.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) d.push_back(to_truth.Distance(v));
  double sum = 0, sum2 = 0;
  for (double x : d) sum += x, sum2 += x * x;
  out.mean = sum / d.size();
  out.rmse = std::sqrt(sum2 / d.size());
  std::nth_element(d.begin(), d.begin() + d.size() * 9 / 10, d.end());
  out.p90 = d[d.size() * 9 / 10];
  if (!mesh.triangles.empty()) {
    const MeshDistance to_mesh(mesh, tolerance, std::max(0.05, tolerance));
    const auto samples = SampleSurface(t, spacing);
    std::size_t near = 0;
    for (const auto& s : samples) near += to_mesh.Distance(s) < tolerance;
    out.truth_samples = samples.size();
    out.completeness = samples.empty() ? 0.0 : static_cast<double>(near) / samples.size();
  }
  return out;
}

Sparsification MapConfidenceQuality(const std::vector<Eigen::Vector3f>& centers, const std::vector<float>& stored_distance,
                                    const std::vector<float>& confidence, const MeshDistance& truth) {
  if (stored_distance.size() != centers.size() || confidence.size() != centers.size())
    throw std::invalid_argument("MapConfidenceQuality: one distance and one confidence per voxel centre");
  std::vector<float> error(centers.size());
  for (std::size_t i = 0; i < centers.size(); ++i)
    error[i] = static_cast<float>(std::abs(truth.Distance(centers[i]) - std::abs(stored_distance[i])));
  return ComputeSparsification(error, confidence);
}

}  // namespace confmap
