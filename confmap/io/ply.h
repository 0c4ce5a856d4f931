// PLY files (binary little-endian), the format MeshLab, CloudCompare and Open3D all open.
// Owns: writing Mesh and PointCloud, reading back vertices (+ faces) of any PLY mesh with float
// or double coordinates (ground-truth meshes, test round-trips) and of point clouds with their
// properties (a run's surface voxels, for `confmap view`).
#pragma once

#include <string>

#include "confmap/core/mesh.h"

namespace confmap {

// Vertices with optional normals (nx ny nz), colour (red green blue) and a `confidence` float;
// faces as uchar-count int lists. Written atomically.
void WritePly(const std::string& path, const Mesh& mesh);

// Points with optional colour and every named float property. Written atomically.
void WritePly(const std::string& path, const PointCloud& cloud);

// Reads vertex positions, their `confidence` where the file has one, and triangular faces
// (binary little-endian or ASCII). Throws naming the file and what is wrong.
Mesh ReadPlyMesh(const std::string& path);

// Reads the vertices as points: colour from red/green/blue, every other scalar property but the
// normals as a named float property, the origin from a `comment origin` line.
PointCloud ReadPlyCloud(const std::string& path);

}  // namespace confmap
