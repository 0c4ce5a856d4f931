#include "confmap/sim/scene.h"

#include <cmath>
#include <limits>

#include "confmap/core/parallel.h"

namespace confmap::sim {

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

int Scene::Add(std::shared_ptr<const Shape> shape) {
  shapes_.push_back(std::move(shape));
  return static_cast<int>(shapes_.size()) - 1;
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

}  // namespace confmap::sim
