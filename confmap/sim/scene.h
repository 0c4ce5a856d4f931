// Analytic worlds with exact ground truth. Owns: shapes (planes, spheres, boxes, rooms) that a ray
// can hit and that have an exact signed distance, a Scene made of them, and depth rendering from a
// pinhole camera. Used by the simulator, the benchmarks and the tests as the truth to compare to.
// Does not own: image formation (colour, water, noise) or trajectories.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "confmap/core/camera.h"

namespace confmap::sim {

struct Hit {
  double t = 0;             // ray parameter: point = origin + t·direction
  Eigen::Vector3d normal;   // unit, facing the ray origin
  int shape = -1;           // index of the shape in its scene
};

class Shape {
 public:
  virtual ~Shape() = default;
  // First intersection with t > t_min; direction need not be unit length.
  virtual std::optional<Hit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                       double t_min) const = 0;
  // Exact signed distance: positive in free space, negative inside the solid.
  virtual double SignedDistance(const Eigen::Vector3d& p) const = 0;
};

// Half-space below a plane: free space on the side the normal points to.
class Plane : public Shape {
 public:
  Plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal);
  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  double SignedDistance(const Eigen::Vector3d& p) const override;

 private:
  Eigen::Vector3d point_, normal_;
};

class Sphere : public Shape {
 public:
  Sphere(const Eigen::Vector3d& center, double radius);
  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  double SignedDistance(const Eigen::Vector3d& p) const override;

 private:
  Eigen::Vector3d center_;
  double radius_;
};

// Axis-aligned box. `inside_out` makes it a room: free space inside, solid outside the walls.
class Box : public Shape {
 public:
  Box(const Eigen::Vector3d& min, const Eigen::Vector3d& max, bool inside_out = false);
  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  double SignedDistance(const Eigen::Vector3d& p) const override;

 private:
  Eigen::Vector3d min_, max_;
  bool inside_out_;
};

class Scene {
 public:
  int Add(std::shared_ptr<const Shape> shape);
  const std::vector<std::shared_ptr<const Shape>>& shapes() const { return shapes_; }

  std::optional<Hit> Raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min = 1e-6) const;
  // Minimum over the shapes: exact for solids that do not overlap.
  double SignedDistance(const Eigen::Vector3d& p) const;

 private:
  std::vector<std::shared_ptr<const Shape>> shapes_;
};

// z-depth (metres, CV_32F) of every pixel centre seen from T_world_cam; 0 where nothing is hit
// or the hit is beyond max_depth.
cv::Mat RenderDepth(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam,
                    double max_depth = 1e9);

}  // namespace confmap::sim
