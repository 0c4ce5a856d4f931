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

struct Mesh {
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
  std::vector<Eigen::Vector3f> points;
  std::vector<Rgb> colors;  // empty or one per point
  std::vector<Property> properties;
};

}  // namespace confmap
