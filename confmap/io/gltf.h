// glTF 2.0 binary (.glb) meshes, for Blender, three.js and other web tools.
// Owns: the container (header, JSON and BIN chunks), accessors and the axis change: glTF is +Y up
// and confmap's world is +Z up, so a root node turns the map into glTF's frame and importers that
// convert back (Blender) show it as it was. Does not own: colours (the caller's Mesh::colors).
#pragma once

#include <string>

#include "confmap/core/mesh.h"

namespace confmap {

// One triangle mesh: POSITION; NORMAL, COLOR_0 (RGBA bytes) and the application attribute
// _CONFIDENCE (float) where the mesh has them. Mesh::origin goes into the root node's extras as
// "origin" (world metres), not into its translation, so float consumers keep millimetres.
// Written atomically; throws confmap::Error naming the file when sizes disagree or an index is
// out of range.
void WriteGlb(const std::string& path, const Mesh& mesh);

}  // namespace confmap
