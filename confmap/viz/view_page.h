// view.html: one self-contained page (docs/viewer.md) with the map's mesh, surface voxels, camera
// path, ESDF slice and a run's figures, and the viewer script (viewer_script.h).
// Owns: what goes into the page, its layout, the decimation of maps too large to carry, and the
// ordering by confidence that lets the page's threshold keep a prefix.
// Does not own: the viewer's behaviour (web/src), where the map or the figures come from.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/core/mesh.h"
#include "confmap/viz/esdf_slice.h"
#include "confmap/viz/plots.h"

namespace confmap {

struct ViewData {
  std::string title;
  // The mesh's confidence is the mean pixel confidence its vertices interpolate (the paper's, the
  // one mesh.ply and the mesh thresholds use); the voxels' is what they report
  // (mapper.mesh.voxel_confidence), which may be another.
  Mesh mesh;
  PointCloud voxels;  // surface voxels (centres) with the properties confidence, weight, distance, distance_std, observations
  std::vector<Eigen::Vector3f> trajectory;  // camera centres in the map frame (mesh.origin), time order
  EsdfSliceGrid esdf_slice;                 // empty: none
  float esdf_max_distance = 2.0f;           // metres: the slice's colour scale
  float voxel_size = 0.05f;
  float confidence_min = 0.0f, confidence_max = 1.0f;  // the VIBGYOR scale
  nlohmann::json metrics = nlohmann::json::object();
  std::optional<SparsificationPlot> sparsification;
};

struct ViewPageOptions {
  std::size_t max_triangles = 400000;  // more are decimated by vertex clustering
  std::size_t max_voxels = 200000;     // more are thinned evenly along the confidence order
};

// Writes the page atomically. Throws confmap::Error when this build has no viewer
// (ViewerAvailable() is false), or the voxels lack a property the page needs.
void WriteViewPage(const std::string& path, const ViewData& data, const ViewPageOptions& options = {});

// The mesh with vertices merged per cell of `cell` metres (mean position and confidence) and
// triangles that collapse dropped. Exposed for tests.
Mesh ClusterVertices(const Mesh& mesh, float cell);

}  // namespace confmap
