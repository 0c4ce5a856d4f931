#include "confmap/sim/heightfield.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "confmap/core/error.h"

namespace confmap::sim {
namespace {

// Möller–Trumbore; the direction need not be unit length. Edges are widened by a hair so that rays
// through a shared edge do not slip between two triangles.
bool RayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& v0,
                 const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, double& t) {
  constexpr double kEdge = 1e-9;
  const Eigen::Vector3d e1 = v1 - v0, e2 = v2 - v0, pvec = d.cross(e2);
  const double det = e1.dot(pvec);
  if (std::abs(det) < 1e-18) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d tvec = o - v0;
  const double u = tvec.dot(pvec) * inv;
  if (u < -kEdge || u > 1 + kEdge) return false;
  const Eigen::Vector3d qvec = tvec.cross(e1);
  const double v = d.dot(qvec) * inv;
  if (v < -kEdge || u + v > 1 + kEdge) return false;
  t = e2.dot(qvec) * inv;
  return true;
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

Heightfield::Heightfield(double x0, double y0, double cell, int nx, int ny, std::vector<float> heights)
    : x0_(x0), y0_(y0), cell_(cell), nx_(nx), ny_(ny), heights_(std::move(heights)) {
  if (!(cell > 0) || nx < 1 || ny < 1) Fail("heightfield: needs a positive cell size and at least one cell");
  if (heights_.size() != static_cast<std::size_t>(nx + 1) * (ny + 1))
    Fail("heightfield: {} heights for a {}x{} grid (expected {})", heights_.size(), nx, ny, (nx + 1) * (ny + 1));
  cell_min_.resize(static_cast<std::size_t>(nx) * ny);
  cell_max_.resize(cell_min_.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const float a = H(i, j), b = H(i + 1, j), c = H(i, j + 1), d = H(i + 1, j + 1);
      cell_min_[j * nx + i] = std::min({a, b, c, d});
      cell_max_[j * nx + i] = std::max({a, b, c, d});
    }
  min_height_ = *std::min_element(cell_min_.begin(), cell_min_.end());
  max_height_ = *std::max_element(cell_max_.begin(), cell_max_.end());
}

double Heightfield::HeightAt(double x, double y) const {
  const double gx = std::clamp((x - x0_) / cell_, 0.0, static_cast<double>(nx_));
  const double gy = std::clamp((y - y0_) / cell_, 0.0, static_cast<double>(ny_));
  const int i = std::min(static_cast<int>(gx), nx_ - 1), j = std::min(static_cast<int>(gy), ny_ - 1);
  const double fx = gx - i, fy = gy - j;
  const double h00 = H(i, j), h10 = H(i + 1, j), h01 = H(i, j + 1), h11 = H(i + 1, j + 1);
  // Cells split along the (i, j)–(i+1, j+1) diagonal.
  if (fx >= fy) return h00 + fx * (h10 - h00) + fy * (h11 - h10);
  return h00 + fy * (h01 - h00) + fx * (h11 - h01);
}

bool Heightfield::IntersectCell(int i, int j, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                double t_max, Hit& hit) const {
  const Eigen::Vector3d v00 = Vertex(i, j), v10 = Vertex(i + 1, j), v01 = Vertex(i, j + 1), v11 = Vertex(i + 1, j + 1);
  double best = std::numeric_limits<double>::infinity(), t;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  if (RayTriangle(o, d, v00, v10, v11, t) && t > t_min && t <= t_max && t < best) {
    best = t;
    normal = (v10 - v00).cross(v11 - v00);
  }
  if (RayTriangle(o, d, v00, v11, v01, t) && t > t_min && t <= t_max && t < best) {
    best = t;
    normal = (v11 - v00).cross(v01 - v00);
  }
  if (!std::isfinite(best)) return false;
  normal.normalize();
  if (normal.dot(d) > 0) normal = -normal;
  hit = Hit{best, normal, -1};
  return true;
}

std::optional<Hit> Heightfield::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  // Clip the ray to the grid's bounding box, then visit the cells it crosses in order.
  const Eigen::Vector3d lo(x0_, y0_, min_height_ - 1e-6), hi(x0_ + nx_ * cell_, y0_ + ny_ * cell_, max_height_ + 1e-6);
  double t0 = t_min, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < lo[k] || o[k] > hi[k]) return std::nullopt;
      continue;
    }
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1) return std::nullopt;
  const Eigen::Vector3d start = o + t0 * d;
  int i = std::clamp(static_cast<int>(std::floor((start.x() - x0_) / cell_)), 0, nx_ - 1);
  int j = std::clamp(static_cast<int>(std::floor((start.y() - y0_) / cell_)), 0, ny_ - 1);
  const double inf = std::numeric_limits<double>::infinity();
  const int step_i = d.x() > 0 ? 1 : -1, step_j = d.y() > 0 ? 1 : -1;
  const double delta_i = std::abs(d.x()) > 1e-15 ? cell_ / std::abs(d.x()) : inf;
  const double delta_j = std::abs(d.y()) > 1e-15 ? cell_ / std::abs(d.y()) : inf;
  double next_i = std::abs(d.x()) > 1e-15 ? (x0_ + (i + (step_i > 0 ? 1 : 0)) * cell_ - o.x()) / d.x() : inf;
  double next_j = std::abs(d.y()) > 1e-15 ? (y0_ + (j + (step_j > 0 ? 1 : 0)) * cell_ - o.y()) / d.y() : inf;
  double enter = t0;
  constexpr double kSlack = 1e-9;
  while (true) {
    const double exit = std::min({next_i, next_j, t1});
    const double za = o.z() + enter * d.z(), zb = o.z() + exit * d.z();
    const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
    if (std::max(za, zb) >= cell_min_[c] - 1e-6 && std::min(za, zb) <= cell_max_[c] + 1e-6) {
      Hit hit;
      if (IntersectCell(i, j, o, d, t_min, inf, hit)) return hit;
    }
    if (exit >= t1 - kSlack) return std::nullopt;
    if (next_i < next_j) {
      i += step_i;
      enter = next_i;
      next_i += delta_i;
    } else {
      j += step_j;
      enter = next_j;
      next_j += delta_j;
    }
    if (i < 0 || i >= nx_ || j < 0 || j >= ny_) return std::nullopt;
  }
}

double Heightfield::SignedDistance(const Eigen::Vector3d& p) const {
  const double cx = std::clamp(p.x(), x0_, x0_ + nx_ * cell_), cy = std::clamp(p.y(), y0_, y0_ + ny_ * cell_);
  const double h = HeightAt(cx, cy);
  const double sign = p.z() >= h ? 1.0 : -1.0;
  // The surface point straight above or below bounds the distance; search the cells within it.
  double best = (p - Eigen::Vector3d(cx, cy, h)).norm();
  const int i0 = std::max(0, static_cast<int>(std::floor((p.x() - best - x0_) / cell_)));
  const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((p.x() + best - x0_) / cell_)));
  const int j0 = std::max(0, static_cast<int>(std::floor((p.y() - best - y0_) / cell_)));
  const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((p.y() + best - y0_) / cell_)));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const double gx = std::max({x0_ + i * cell_ - p.x(), p.x() - (x0_ + (i + 1) * cell_), 0.0});
      const double gy = std::max({y0_ + j * cell_ - p.y(), p.y() - (y0_ + (j + 1) * cell_), 0.0});
      const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
      const double gz = std::max({cell_min_[c] - p.z(), p.z() - cell_max_[c], 0.0});
      if (gx * gx + gy * gy + gz * gz >= best * best) continue;
      const Eigen::Vector3d v00 = Vertex(i, j), v10 = Vertex(i + 1, j), v01 = Vertex(i, j + 1), v11 = Vertex(i + 1, j + 1);
      best = std::min(best, (p - ClosestOnTriangle(p, v00, v10, v11)).norm());
      best = std::min(best, (p - ClosestOnTriangle(p, v00, v11, v01)).norm());
    }
  return sign * best;
}

bool Heightfield::Inside(const Eigen::Vector3d& p, double margin) const {
  return p.z() < HeightAt(p.x(), p.y()) - margin;
}

void Heightfield::Triangulate(double, Mesh& mesh) const {
  const int base = static_cast<int>(mesh.vertices.size());
  for (int j = 0; j <= ny_; ++j)
    for (int i = 0; i <= nx_; ++i) {
      mesh.vertices.push_back(Vertex(i, j).cast<float>());
      const double dx = (H(std::min(i + 1, nx_), j) - H(std::max(i - 1, 0), j)) / ((std::min(i + 1, nx_) - std::max(i - 1, 0)) * cell_);
      const double dy = (H(i, std::min(j + 1, ny_)) - H(i, std::max(j - 1, 0))) / ((std::min(j + 1, ny_) - std::max(j - 1, 0)) * cell_);
      mesh.normals.push_back(Eigen::Vector3d(-dx, -dy, 1).normalized().cast<float>());
    }
  auto index = [&](int i, int j) { return base + j * (nx_ + 1) + i; };
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      mesh.triangles.emplace_back(index(i, j), index(i + 1, j), index(i + 1, j + 1));
      mesh.triangles.emplace_back(index(i, j), index(i + 1, j + 1), index(i, j + 1));
    }
}

}  // namespace confmap::sim
