#include "confmap/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "confmap/core/parallel.h"

namespace confmap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kChordError = 0.0005;  // metres: how far a curved surface's triangles may sag

// Segments around a circle of radius r: edges no longer than `resolution`, sag under kChordError.
int CircleSegments(double r, double resolution) {
  const double by_length = 2 * kPi * r / resolution;
  const double by_sag = r > kChordError ? 2 * kPi / (2 * std::acos(1 - kChordError / r)) : 8.0;
  return std::max(8, static_cast<int>(std::ceil(std::max(by_length, by_sag))));
}

int Steps(double length, double resolution) { return std::max(1, static_cast<int>(std::ceil(length / resolution))); }

// A (nu+1)×(nv+1) vertex grid over origin + a·u + b·v (a, b ∈ [0, 1]) facing `normal`.
void AddGrid(Mesh& mesh, const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v, int nu,
             int nv, const Eigen::Vector3d& normal) {
  const int base = static_cast<int>(mesh.vertices.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      mesh.vertices.push_back((origin + u * (double(i) / nu) + v * (double(j) / nv)).cast<float>());
      mesh.normals.push_back(normal.cast<float>());
    }
  const bool ccw = u.cross(v).dot(normal) > 0;
  auto index = [&](int i, int j) { return base + j * (nu + 1) + i; };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = index(i, j), b = index(i + 1, j), c = index(i + 1, j + 1), d = index(i, j + 1);
      if (ccw) {
        mesh.triangles.emplace_back(a, b, c);
        mesh.triangles.emplace_back(a, c, d);
      } else {
        mesh.triangles.emplace_back(a, c, b);
        mesh.triangles.emplace_back(a, d, c);
      }
    }
}

// Grid on an axis-aligned rectangle: `axis` is the constant coordinate, the others span [lo, hi].
void AddAxisRectangle(Mesh& mesh, int axis, double value, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                      double normal_sign, double resolution) {
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  Eigen::Vector3d origin = lo, u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  origin[axis] = value;
  u[a] = hi[a] - lo[a];
  v[b] = hi[b] - lo[b];
  n[axis] = normal_sign;
  AddGrid(mesh, origin, u, v, Steps(u[a], resolution), Steps(v[b], resolution), n);
}

// Two unit vectors completing `axis` to a right-handed frame.
void Perpendiculars(const Eigen::Vector3d& axis, Eigen::Vector3d& a, Eigen::Vector3d& b) {
  const Eigen::Vector3d helper = std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  a = axis.cross(helper).normalized();
  b = axis.cross(a);
}

// Disk of radius r around `center` facing `normal`, as concentric rings of `segments` vertices.
void AddDisk(Mesh& mesh, const Eigen::Vector3d& center, const Eigen::Vector3d& normal, double r, int segments,
             double resolution) {
  Eigen::Vector3d a, b;
  Perpendiculars(normal, a, b);  // a × b = normal, so increasing angle is counter-clockwise seen from `normal`
  const int rings = Steps(r, resolution);
  const int centre = static_cast<int>(mesh.vertices.size());
  mesh.vertices.push_back(center.cast<float>());
  mesh.normals.push_back(normal.cast<float>());
  for (int k = 1; k <= rings; ++k)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * kPi * s / segments, rho = r * k / rings;
      mesh.vertices.push_back((center + rho * (std::cos(phi) * a + std::sin(phi) * b)).cast<float>());
      mesh.normals.push_back(normal.cast<float>());
    }
  auto ring = [&](int k, int s) { return centre + 1 + (k - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) mesh.triangles.emplace_back(centre, ring(1, s), ring(1, s + 1));
  for (int k = 1; k < rings; ++k)
    for (int s = 0; s < segments; ++s) {
      mesh.triangles.emplace_back(ring(k, s), ring(k + 1, s), ring(k + 1, s + 1));
      mesh.triangles.emplace_back(ring(k, s), ring(k + 1, s + 1), ring(k, s + 1));
    }
}

const Material& DefaultMaterial() {
  static const Material material;
  return material;
}

const Material& ApplyPatches(const std::vector<Patch>& patches, const Material& base, const Eigen::Vector3d& point,
                             const Eigen::Vector3d& normal) {
  for (auto it = patches.rbegin(); it != patches.rend(); ++it) {
    if (!it->box.contains(point)) continue;
    if (!it->normal.isZero() && normal.dot(it->normal.normalized()) < 0.7) continue;
    return it->material;
  }
  return base;
}

}  // namespace

Plane::Plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) : point_(point), normal_(normal.normalized()) {}

std::optional<Hit> Plane::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  const double denom = normal_.dot(d);
  if (std::abs(denom) < 1e-12) return std::nullopt;
  const double t = normal_.dot(point_ - o) / denom;
  if (t <= t_min) return std::nullopt;
  return Hit{t, denom < 0 ? normal_ : Eigen::Vector3d(-normal_), -1};
}

double Plane::SignedDistance(const Eigen::Vector3d& p) const { return normal_.dot(p - point_); }

Sphere::Sphere(const Eigen::Vector3d& center, double radius) : center_(center), radius_(radius) {}

std::optional<Hit> Sphere::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  const Eigen::Vector3d oc = o - center_;
  const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - radius_ * radius_;
  const double disc = b * b - a * c;
  if (disc < 0) return std::nullopt;
  const double s = std::sqrt(disc);
  for (double t : {(-b - s) / a, (-b + s) / a}) {
    if (t > t_min) {
      Eigen::Vector3d n = (o + t * d - center_) / radius_;
      if (n.dot(d) > 0) n = -n;
      return Hit{t, n, -1};
    }
  }
  return std::nullopt;
}

double Sphere::SignedDistance(const Eigen::Vector3d& p) const { return (p - center_).norm() - radius_; }

void Sphere::Triangulate(double resolution, Mesh& mesh) const {
  const int segments = CircleSegments(radius_, resolution), rings = std::max(4, segments / 2);
  const int base = static_cast<int>(mesh.vertices.size());
  auto add = [&](const Eigen::Vector3d& n) {
    mesh.vertices.push_back((center_ + radius_ * n).cast<float>());
    mesh.normals.push_back(n.cast<float>());
  };
  add(Eigen::Vector3d::UnitZ());
  for (int k = 1; k < rings; ++k) {
    const double theta = kPi * k / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * kPi * s / segments;
      add({std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)});
    }
  }
  add(-Eigen::Vector3d::UnitZ());
  const int south = static_cast<int>(mesh.vertices.size()) - 1;
  auto ring = [&](int k, int s) { return base + 1 + (k - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) {
    mesh.triangles.emplace_back(base, ring(1, s), ring(1, s + 1));
    mesh.triangles.emplace_back(south, ring(rings - 1, s + 1), ring(rings - 1, s));
  }
  for (int k = 1; k < rings - 1; ++k)
    for (int s = 0; s < segments; ++s) {
      mesh.triangles.emplace_back(ring(k, s), ring(k + 1, s), ring(k + 1, s + 1));
      mesh.triangles.emplace_back(ring(k, s), ring(k + 1, s + 1), ring(k, s + 1));
    }
}

Box::Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max, bool inside_out)
    : min_(min), max_(max), inside_out_(inside_out) {}

std::optional<Hit> Box::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  // Slab method: entry and exit parameters; a room is hit at the exit, a solid box at the entry.
  double t_near = -std::numeric_limits<double>::infinity(), t_far = std::numeric_limits<double>::infinity();
  int axis_near = -1, axis_far = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < min_[k] || o[k] > max_[k]) return std::nullopt;
      continue;
    }
    double t0 = (min_[k] - o[k]) / d[k], t1 = (max_[k] - o[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) t_near = t0, axis_near = k;
    if (t1 < t_far) t_far = t1, axis_far = k;
  }
  if (t_near > t_far) return std::nullopt;
  for (auto [t, axis] : {std::pair{t_near, axis_near}, std::pair{t_far, axis_far}}) {
    if (t > t_min && axis >= 0) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = d[axis] > 0 ? -1 : 1;
      return Hit{t, n, -1};
    }
  }
  return std::nullopt;
}

double Box::SignedDistance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d center = 0.5 * (min_ + max_), half = 0.5 * (max_ - min_);
  const Eigen::Vector3d q = (p - center).cwiseAbs() - half;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  const double sd = outside + inside;  // positive outside the box
  return inside_out_ ? -sd : sd;
}

void Box::Triangulate(double resolution, Mesh& mesh) const {
  const double into_free = inside_out_ ? -1 : 1;  // a room's faces look inwards
  for (int axis = 0; axis < 3; ++axis) {
    AddAxisRectangle(mesh, axis, min_[axis], min_, max_, -into_free, resolution);
    AddAxisRectangle(mesh, axis, max_[axis], min_, max_, into_free, resolution);
  }
}

Cylinder::Cylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius, double half_length)
    : center_(center), axis_(axis.normalized()), radius_(radius), half_length_(half_length) {}

std::optional<Hit> Cylinder::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  const Eigen::Vector3d oc = o - center_;
  const double oa = oc.dot(axis_), da = d.dot(axis_);
  const Eigen::Vector3d op = oc - oa * axis_, dp = d - da * axis_;
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  const double a = dp.squaredNorm(), b = op.dot(dp), c = op.squaredNorm() - radius_ * radius_;
  if (a > 1e-18) {
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      for (double t : {(-b - s) / a, (-b + s) / a}) {
        if (t > t_min && t < best && std::abs(oa + t * da) <= half_length_) {
          best = t;
          normal = (op + t * dp) / radius_;
          break;
        }
      }
    }
  }
  if (std::abs(da) > 1e-15) {
    for (double side : {-1.0, 1.0}) {
      const double t = (side * half_length_ - oa) / da;
      if (t > t_min && t < best && (op + t * dp).squaredNorm() <= radius_ * radius_) {
        best = t;
        normal = side * axis_;
      }
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  if (normal.dot(d) > 0) normal = -normal;
  return Hit{best, normal, -1};
}

double Cylinder::SignedDistance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = p - center_;
  const double axial = q.dot(axis_);
  const double dr = (q - axial * axis_).norm() - radius_, da = std::abs(axial) - half_length_;
  const double outside = std::hypot(std::max(dr, 0.0), std::max(da, 0.0));
  return outside + std::min(std::max(dr, da), 0.0);
}

void Cylinder::Triangulate(double resolution, Mesh& mesh) const {
  Eigen::Vector3d a, b;
  Perpendiculars(axis_, a, b);
  const int segments = CircleSegments(radius_, resolution), rows = Steps(2 * half_length_, resolution);
  const int base = static_cast<int>(mesh.vertices.size());
  for (int k = 0; k <= rows; ++k) {
    const double along = -half_length_ + 2 * half_length_ * k / rows;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * kPi * s / segments;
      const Eigen::Vector3d n = std::cos(phi) * a + std::sin(phi) * b;
      mesh.vertices.push_back((center_ + along * axis_ + radius_ * n).cast<float>());
      mesh.normals.push_back(n.cast<float>());
    }
  }
  auto index = [&](int k, int s) { return base + k * segments + (s % segments); };
  for (int k = 0; k < rows; ++k)
    for (int s = 0; s < segments; ++s) {  // a × b = axis: increasing phi runs counter-clockwise about the axis
      mesh.triangles.emplace_back(index(k, s), index(k, s + 1), index(k + 1, s + 1));
      mesh.triangles.emplace_back(index(k, s), index(k + 1, s + 1), index(k + 1, s));
    }
  AddDisk(mesh, center_ + half_length_ * axis_, axis_, radius_, segments, resolution);
  AddDisk(mesh, center_ - half_length_ * axis_, -axis_, radius_, segments, resolution);
}

Basin::Basin(const Eigen::Vector3d& min, const Eigen::Vector3d& max) : min_(min), max_(max) {}

std::optional<Hit> Basin::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const {
  // The five inner faces; a face is hit where the ray meets its plane inside its rectangle.
  double best = std::numeric_limits<double>::infinity();
  int best_axis = -1;
  auto try_face = [&](int axis, double value) {
    if (std::abs(d[axis]) < 1e-15) return;
    const double t = (value - o[axis]) / d[axis];
    if (!(t > t_min && t < best)) return;
    const Eigen::Vector3d p = o + t * d;
    for (int k = 0; k < 3; ++k) {
      if (k == axis) continue;
      if (p[k] < min_[k] || p[k] > max_[k]) return;
    }
    best = t;
    best_axis = axis;
  };
  try_face(2, min_.z());
  for (int axis = 0; axis < 2; ++axis) {
    try_face(axis, min_[axis]);
    try_face(axis, max_[axis]);
  }
  if (best_axis < 0) return std::nullopt;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[best_axis] = d[best_axis] > 0 ? -1 : 1;
  return Hit{best, n, -1};
}

double Basin::SignedDistance(const Eigen::Vector3d& p) const {
  // Free space F = (footprint × (z0, ∞)) ∪ (R² × (z1, ∞)); solid S = {z ≤ z0} ∪ (outside footprint × (−∞, z1]).
  const bool in_footprint = p.x() > min_.x() && p.x() < max_.x() && p.y() > min_.y() && p.y() < max_.y();
  const bool free = (in_footprint && p.z() > min_.z()) || p.z() > max_.z();
  if (free) {
    const double to_floor = p.z() - min_.z();
    double to_walls;
    if (in_footprint) {
      const double h = std::min({p.x() - min_.x(), max_.x() - p.x(), p.y() - min_.y(), max_.y() - p.y()});
      to_walls = std::hypot(h, std::max(0.0, p.z() - max_.z()));
    } else {
      to_walls = p.z() - max_.z();
    }
    return std::min(to_floor, to_walls);
  }
  // Inside the solid: distance to the column above the footprint, or up to the water surface level.
  const double dx = std::max({min_.x() - p.x(), p.x() - max_.x(), 0.0});
  const double dy = std::max({min_.y() - p.y(), p.y() - max_.y(), 0.0});
  const double dz = std::max(min_.z() - p.z(), 0.0);
  const double to_column = std::sqrt(dx * dx + dy * dy + dz * dz);
  return -std::min(to_column, max_.z() - p.z());
}

void Basin::Triangulate(double resolution, Mesh& mesh) const {
  AddAxisRectangle(mesh, 2, min_.z(), min_, max_, 1, resolution);
  for (int axis = 0; axis < 2; ++axis) {
    AddAxisRectangle(mesh, axis, min_[axis], min_, max_, 1, resolution);
    AddAxisRectangle(mesh, axis, max_[axis], min_, max_, -1, resolution);
  }
}

int Scene::Add(std::shared_ptr<const Shape> shape) { return Add(std::move(shape), Material{}); }

int Scene::Add(std::shared_ptr<const Shape> shape, const Material& material) {
  shapes_.push_back(std::move(shape));
  materials_.push_back(material);
  return static_cast<int>(shapes_.size()) - 1;
}

void Scene::AddPatch(const Patch& patch) { patches_.push_back(patch); }

const Material& Scene::MaterialAt(const Hit& hit, const Eigen::Vector3d& point) const {
  const Material& base =
      hit.shape >= 0 && hit.shape < static_cast<int>(materials_.size()) ? materials_[hit.shape] : DefaultMaterial();
  return ApplyPatches(patches_, base, point, hit.normal);
}

Region Scene::RegionNear(const Eigen::Vector3d& p, double max_distance) const {
  int nearest = -1;
  double nearest_sd = 0;
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    const double sd = shapes_[i]->SignedDistance(p);
    if (nearest < 0 || std::abs(sd) < std::abs(nearest_sd)) nearest = static_cast<int>(i), nearest_sd = sd;
  }
  if (nearest < 0 || std::abs(nearest_sd) > max_distance) return Region::kNone;
  const Shape& shape = *shapes_[nearest];
  constexpr double h = 1e-5;
  Eigen::Vector3d gradient;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = h;
    gradient[k] = (shape.SignedDistance(p + e) - shape.SignedDistance(p - e)) / (2 * h);
  }
  if (gradient.norm() < 1e-9) return materials_[nearest].region;
  gradient.normalize();
  return ApplyPatches(patches_, materials_[nearest], p - nearest_sd * gradient, gradient).region;
}

std::optional<Hit> Scene::Raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min) const {
  std::optional<Hit> best;
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    auto hit = shapes_[i]->Intersect(origin, direction, t_min);
    if (hit && (!best || hit->t < best->t)) {
      best = hit;
      best->shape = static_cast<int>(i);
    }
  }
  return best;
}

double Scene::SignedDistance(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& shape : shapes_) best = std::min(best, shape->SignedDistance(p));
  return best;
}

cv::Mat RenderDepth(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam, double max_depth) {
  cv::Mat depth(camera.height, camera.width, CV_32F, cv::Scalar(0));
  const Eigen::Vector3d origin = T_world_cam.translation();
  const Eigen::Matrix3d R = T_world_cam.rotation();
  ParallelFor(camera.height, 0, [&](std::size_t v) {
    float* row = depth.ptr<float>(static_cast<int>(v));
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray_cam = camera.Ray(u, static_cast<double>(v));  // z = 1, so t is depth
      auto hit = scene.Raycast(origin, R * ray_cam);
      if (hit && hit->t <= max_depth) row[u] = static_cast<float>(hit->t);
    }
  });
  return depth;
}

cv::Mat RenderRegions(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam) {
  cv::Mat regions(camera.height, camera.width, CV_8U, cv::Scalar(0));
  const Eigen::Vector3d origin = T_world_cam.translation();
  const Eigen::Matrix3d R = T_world_cam.rotation();
  ParallelFor(camera.height, 0, [&](std::size_t v) {
    uint8_t* row = regions.ptr<uint8_t>(static_cast<int>(v));
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray = R * camera.Ray(u, static_cast<double>(v));
      if (auto hit = scene.Raycast(origin, ray))
        row[u] = static_cast<uint8_t>(scene.RegionAt(*hit, origin + hit->t * ray));
    }
  });
  return regions;
}

Mesh GroundTruthMesh(const Scene& scene, double resolution, const Eigen::AlignedBox3d& keep) {
  constexpr double kHiddenMargin = 1e-4;  // metres: a face this deep inside another solid is hidden
  Mesh out;
  const auto& shapes = scene.shapes();
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    Mesh part;
    shapes[i]->Triangulate(resolution, part);
    if (part.triangles.empty()) continue;
    std::vector<uint8_t> kept(part.triangles.size(), 0);
    std::vector<Region> region(part.triangles.size(), Region::kNone);
    ParallelFor(part.triangles.size(), 0, [&](std::size_t t) {
      const Eigen::Vector3i& tri = part.triangles[t];
      const Eigen::Vector3d a = part.vertices[tri[0]].cast<double>(), b = part.vertices[tri[1]].cast<double>(),
                            c = part.vertices[tri[2]].cast<double>();
      const Eigen::Vector3d centre = (a + b + c) / 3;
      if (!keep.contains(centre)) return;
      for (std::size_t j = 0; j < shapes.size(); ++j)
        if (j != i && shapes[j]->Inside(centre, kHiddenMargin)) return;
      kept[t] = 1;
      const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
      Hit hit{0, normal, static_cast<int>(i)};
      region[t] = scene.RegionAt(hit, centre);
    });
    std::vector<int> remap(part.vertices.size(), -1);
    for (std::size_t t = 0; t < part.triangles.size(); ++t) {
      if (!kept[t]) continue;
      Eigen::Vector3i tri;
      for (int k = 0; k < 3; ++k) {
        const int v = part.triangles[t][k];
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(out.vertices.size());
          out.vertices.push_back(part.vertices[v]);
          out.normals.push_back(part.normals[v]);
          out.colors.push_back(RegionColor(region[t]));
        }
        tri[k] = remap[v];
      }
      out.triangles.push_back(tri);
    }
  }
  return out;
}

}  // namespace confmap::sim
