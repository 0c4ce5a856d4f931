// Triangle meshes and coloured point clouds as plain data: what marching cubes and the surface
// voxel extractor produce, what the PLY writer and the renderer consume.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace confmap {

using Rgb = std::array<uint8_t, 3>;

// Coordinates are float relative to `origin`, the world position (double, metres) of their
// (0, 0, 0): a map far from the world origin (a survey in UTM) keeps millimetres that way, and
// the PLY files state the origin as a global shift (docs/map_format.md).
struct Mesh {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;    // empty or one per vertex
  std::vector<Rgb> colors;                 // empty or one per vertex
  std::vector<float> confidence;           // empty or one per vertex
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise seen from outside
};

// Points with an optional colour and any number of named float properties per point.
struct PointCloud {
  struct Property {
    std::string name;
    std::vector<float> values;  // one per point
  };
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // as Mesh::origin
  std::vector<Eigen::Vector3f> points;
  std::vector<Rgb> colors;  // empty or one per point
  std::vector<Property> properties;
};

// Re-expresses points relative to `origin` (the shift taken in double, so nothing is lost
// between two nearby origins however far both lie from the world's).
inline void MoveOrigin(std::vector<Eigen::Vector3f>& points, Eigen::Vector3d& from, const Eigen::Vector3d& origin) {
  if (from == origin) return;
  const Eigen::Vector3d shift = from - origin;
  for (Eigen::Vector3f& p : points) p = (p.cast<double>() + shift).cast<float>();
  from = origin;
}
inline void MoveOrigin(Mesh& mesh, const Eigen::Vector3d& origin) { MoveOrigin(mesh.vertices, mesh.origin, origin); }
inline void MoveOrigin(PointCloud& cloud, const Eigen::Vector3d& origin) { MoveOrigin(cloud.points, cloud.origin, origin); }

}  // namespace confmap
