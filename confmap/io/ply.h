// PLY files (binary little-endian), the format MeshLab, CloudCompare and Open3D all open.
// Owns: writing Mesh and PointCloud, reading back vertices (+ faces) of any PLY mesh with float
// or double coordinates (ground-truth meshes, test round-trips).
#pragma once

#include <string>

#include "confmap/core/mesh.h"

namespace confmap {

// Vertices with optional normals (nx ny nz), colour (red green blue) and a `confidence` float;
// faces as uchar-count int lists. Written atomically.
void WritePly(const std::string& path, const Mesh& mesh);

// Points with optional colour and every named float property. Written atomically.
void WritePly(const std::string& path, const PointCloud& cloud);

// Reads vertex positions and triangular faces (binary little-endian or ASCII). Throws naming the
// file and what is wrong.
Mesh ReadPlyMesh(const std::string& path);

}  // namespace confmap
