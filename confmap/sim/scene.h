// Analytic worlds with exact ground truth. Owns: shapes (planes, spheres, boxes, rooms, cylinders,
// open basins; heightfields in heightfield.h) that a ray can hit and that have an exact signed
// distance, a Scene made of them with a material and region per surface, depth and region rendering
// from a pinhole camera, and the triangulated ground-truth surface. Used by the simulator, the
// benchmarks and the tests as the truth to compare to.
// Does not own: image formation (light, water, noise: render.h) or trajectories (trajectory.h).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/core/mesh.h"
#include "confmap/sim/material.h"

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
  // Whether p lies deeper than `margin` inside the solid (used to drop hidden ground-truth faces).
  virtual bool Inside(const Eigen::Vector3d& p, double margin) const { return SignedDistance(p) < -margin; }
  // Appends the surface as triangles no longer than about `resolution` (curved surfaces also within
  // 0.5 mm of the truth), counter-clockwise seen from free space, with unit normals into free
  // space. Unbounded shapes (Plane) add nothing.
  virtual void Triangulate(double resolution, Mesh& mesh) const { (void)resolution, (void)mesh; }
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
  void Triangulate(double resolution, Mesh& mesh) const override;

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
  void Triangulate(double resolution, Mesh& mesh) const override;

 private:
  Eigen::Vector3d min_, max_;
  bool inside_out_;
};

// Solid capped cylinder (pipes, pillars) around `axis` (any direction, normalised here) through
// `center`, reaching half_length either side of it.
class Cylinder : public Shape {
 public:
  Cylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double radius, double half_length);
  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  double SignedDistance(const Eigen::Vector3d& p) const override;
  void Triangulate(double resolution, Mesh& mesh) const override;

 private:
  Eigen::Vector3d center_, axis_;
  double radius_, half_length_;
};

// An open-top basin (a test tank): floor at min.z, four walls up to max.z, free space inside the
// walls and everywhere above max.z (the water surface is not a surface). Solid below the floor and
// outside the walls below max.z.
class Basin : public Shape {
 public:
  Basin(const Eigen::Vector3d& min, const Eigen::Vector3d& max);
  std::optional<Hit> Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min) const override;
  double SignedDistance(const Eigen::Vector3d& p) const override;
  void Triangulate(double resolution, Mesh& mesh) const override;

 private:
  Eigen::Vector3d min_, max_;
};

// Overrides the material of every surface point inside `box` whose normal is within ~45° of
// `normal` (zero: any normal). Used for painted patches such as the tank's dark floor patch.
struct Patch {
  Eigen::AlignedBox3d box;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Material material;
};

class Scene {
 public:
  // Adds a shape with the default Material (region kObject); returns its index.
  int Add(std::shared_ptr<const Shape> shape);
  int Add(std::shared_ptr<const Shape> shape, const Material& material);
  // Later patches win over earlier ones.
  void AddPatch(const Patch& patch);
  const std::vector<std::shared_ptr<const Shape>>& shapes() const { return shapes_; }
  const std::vector<Material>& materials() const { return materials_; }
  const std::vector<Patch>& patches() const { return patches_; }

  // Seed of the procedural textures: the same world looks the same from every camera.
  uint64_t texture_seed() const { return texture_seed_; }
  void set_texture_seed(uint64_t seed) { texture_seed_ = seed; }
  // Downwelling ambient light (lab lights, daylight) in exposure units; an up-facing surface gets
  // all of it, a vertical one half, a down-facing one none.
  double ambient() const { return ambient_; }
  void set_ambient(double ambient) { ambient_ = ambient; }

  std::optional<Hit> Raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min = 1e-6) const;
  // Minimum over the shapes: exact for solids that do not overlap.
  double SignedDistance(const Eigen::Vector3d& p) const;

  // Material and region of the surface point `point` of a ray hit.
  const Material& MaterialAt(const Hit& hit, const Eigen::Vector3d& point) const;
  Region RegionAt(const Hit& hit, const Eigen::Vector3d& point) const { return MaterialAt(hit, point).region; }
  // Region of the surface nearest to any point (e.g. a reconstructed mesh vertex): the point is
  // projected onto the shape with the smallest |signed distance| before patches are looked up.
  // kNone when no surface lies within max_distance.
  Region RegionNear(const Eigen::Vector3d& p, double max_distance = 0.25) const;

 private:
  std::vector<std::shared_ptr<const Shape>> shapes_;
  std::vector<Material> materials_;
  std::vector<Patch> patches_;
  uint64_t texture_seed_ = 0;
  double ambient_ = 0.0;
};

// z-depth (metres, CV_32F) of every pixel centre seen from T_world_cam; 0 where nothing is hit
// or the hit is beyond max_depth.
cv::Mat RenderDepth(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam,
                    double max_depth = 1e9);

// Region label (CV_8U, values of Region) of the surface seen at every pixel centre.
cv::Mat RenderRegions(const Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam);

// Every shape's triangulated surface joined into one mesh, without faces hidden inside another
// shape (an object's base sunk into the floor, the floor under it) and without faces whose centre
// lies outside `keep` (e.g. above the water). Vertex colours are the region colours (RegionColor).
Mesh GroundTruthMesh(const Scene& scene, double resolution,
                     const Eigen::AlignedBox3d& keep = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1e9),
                                                                            Eigen::Vector3d::Constant(1e9)));

}  // namespace confmap::sim
