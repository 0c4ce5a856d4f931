// Jobs on saved maps (map files, io/map_file.h), with no stereo to re-run: `confmap mesh`
// re-meshes and re-renders with other thresholds, `confmap info` describes a map, `confmap merge`
// fuses two dives' maps of one world frame.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "confmap/mesh/marching_cubes.h"
#include "confmap/pipeline/mapper.h"

namespace confmap {

struct MeshMapOptions {
  std::string map;                       // the map file
  MeshOptions mesh = StereoMeshDefaults();
  int render_width = 1600;               // pixels of top.png / side.png
};

template <class V>
void VisitFields(V& v, MeshMapOptions& o) {
  v("map", o.map);
  v("mesh", o.mesh);
  v("render_width", o.render_width);
}

// Writes OUT/mesh.ply (grey), surface_voxels.ply (VIBGYOR), top.png, side.png, config.yaml and,
// last, metrics.json; returns the metrics.
nlohmann::json MeshMap(const MeshMapOptions& options, const std::string& out_dir);

// Blocks, extent, memory, the options that shaped the map, and a histogram of the confidence of
// its observed voxels (ten bins over [0, 1]).
nlohmann::json MapInfo(const std::string& path);

// Fuses map `b` into map `a` voxel by voxel with a's weight update rule (the rule integration
// uses, with b's voxel as one measurement of weight Ω_b and confidence C_b), rebuilds the ESDF
// when a has one, and writes the result to `out`. Throws naming the file whose voxel size, block
// size or update rule differs from a's.
nlohmann::json MergeMaps(const std::string& a, const std::string& b, const std::string& out);

}  // namespace confmap
