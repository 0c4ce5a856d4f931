// view.html for the jobs that write one (run, demo, mesh --map) and for `confmap view`, which
// writes one for results that already exist: a run's folder or a map file.
// Owns: gathering a run's pieces into ViewData. Does not own: the page (viz/view_page.h).
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "confmap/io/map_file.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/viz/map_render.h"
#include "confmap/viz/view_page.h"

namespace confmap {

// The sparsification plot that metrics.json's `map_confidence_sparsification` holds, if any.
std::optional<SparsificationPlot> SparsificationFromMetrics(const nlohmann::json& metrics);

// Writes OUT/view.html; when this build has no viewer, says so in one line (once a process) and
// returns false.
bool WriteView(const std::string& out_dir, const ViewData& data);

// Writes OUT/top.png and side.png (perspective renders of the mesh by confidence),
// confidence_hist.png of the surface voxels, and sparsification.png where there is a plot (ground
// truth); removes a stale sparsification.png otherwise.
void WritePictures(const std::string& out_dir, const Mesh& mesh, const PointCloud& voxels,
                   const std::optional<SparsificationPlot>& sparsification, const MapRenderOptions& render);

// Writes the mesh as glTF binary (io/gltf.h) with vertex colours on the VIBGYOR scale of its
// confidence over [lo, hi], beside mesh.ply.
void WriteConfidenceGlb(const std::string& path, Mesh mesh, float lo, float hi);

// The view of a run's folder: mesh.ply, surface_voxels.ply, and where present metrics.json,
// config.yaml (voxel size, confidence scale) and trajectory.txt. Throws naming the missing file.
ViewData ViewOfRunFolder(const std::string& dir);

// The view of a loaded map from its extracted mesh and surface voxels (mesh thresholds `options`),
// with its ESDF's slice at its esdf.slice_height when it has one.
ViewData ViewOfMap(const LoadedMap& map, const std::string& title, Mesh mesh, PointCloud voxels,
                   const MeshOptions& options);

// The same for a map file, extracted with `options`.
ViewData ViewOfMapFile(const std::string& path, const MeshOptions& options);

}  // namespace confmap
