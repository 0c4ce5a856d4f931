#include "confmap/jobs/view_outputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "confmap/core/atomic_file.h"
#include "confmap/core/colormap.h"
#include "confmap/core/error.h"
#include "confmap/io/gltf.h"
#include "confmap/io/map_file.h"
#include "confmap/io/ply.h"
#include "confmap/io/tum.h"
#include "confmap/viz/viewer_script.h"

namespace confmap {
namespace {

// The value at a path of keys in a YAML file, if every key is there.
template <class T>
std::optional<T> YamlAt(const YAML::Node& root, std::initializer_list<const char*> keys) {
  YAML::Node node = YAML::Clone(root);
  for (const char* key : keys) {
    if (!node.IsMap() || !node[key]) return std::nullopt;
    node = node[key];
  }
  return node.as<T>();
}

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    Fail("{}: not JSON: {}", path, e.what());
  }
}

// Voxel size and confidence scale from a run's config.yaml (mapper.*) or mesh --map's (mesh.*).
void ReadScales(const std::string& path, ViewData& view) {
  YAML::Node config;
  try {
    config = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    Fail("{}: not YAML: {}", path, e.what());
  }
  if (auto size = YamlAt<float>(config, {"mapper", "tsdf", "voxel_size"})) view.voxel_size = *size;
  auto lo = YamlAt<float>(config, {"mapper", "mesh", "confidence_min"});
  auto hi = YamlAt<float>(config, {"mapper", "mesh", "confidence_max"});
  if (!lo || !hi) {
    lo = YamlAt<float>(config, {"mesh", "confidence_min"});
    hi = YamlAt<float>(config, {"mesh", "confidence_max"});
  }
  if (lo && hi) view.confidence_min = *lo, view.confidence_max = *hi;
}

}  // namespace

std::optional<SparsificationPlot> SparsificationFromMetrics(const nlohmann::json& metrics) {
  const auto it = metrics.find("map_confidence_sparsification");
  if (it == metrics.end() || !it->is_object()) return std::nullopt;
  SparsificationPlot plot;
  plot.fractions = it->value("fractions", std::vector<double>{});
  plot.curve = it->value("curve", std::vector<double>{});
  plot.optimal = it->value("optimal", std::vector<double>{});
  plot.random = metrics.value("map_confidence_auc_random", 0.0);
  if (plot.curve.empty() || plot.curve.size() != plot.fractions.size()) return std::nullopt;
  return plot;
}

bool WriteView(const std::string& out_dir, const ViewData& data) {
  if (!ViewerAvailable()) {
    static bool said = false;
    if (!said) spdlog::warn("view.html not written: {}", kNoViewerReason);
    said = true;
    return false;
  }
  WriteViewPage(out_dir + "/view.html", data);
  return true;
}

void WritePictures(const std::string& out_dir, const Mesh& mesh, const PointCloud& voxels,
                   const std::optional<SparsificationPlot>& sparsification, const MapRenderOptions& render) {
  WritePng(out_dir + "/top.png", RenderMapView(mesh, MapView::kTop, render));
  WritePng(out_dir + "/side.png", RenderMapView(mesh, MapView::kSide, render));
  const int width = std::clamp(render.width / 2, 400, 1600);
  std::vector<float> confidence;
  for (const PointCloud::Property& p : voxels.properties)
    if (p.name == "confidence") confidence = p.values;
  WritePng(out_dir + "/confidence_hist.png",
           PlotConfidenceHistogram(confidence, render.confidence_min, render.confidence_max, 20, width));
  if (sparsification)
    WritePng(out_dir + "/sparsification.png", PlotSparsification(*sparsification, width));
  else
    RemoveStaleOutputs(out_dir, {"sparsification.png"});
}

void WriteConfidenceGlb(const std::string& path, Mesh mesh, float lo, float hi) {
  mesh.colors.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    mesh.colors[v] = Vibgyor(mesh.confidence.empty() ? NAN : mesh.confidence[v], lo, hi);
  WriteGlb(path, mesh);
}

ViewData ViewOfRunFolder(const std::string& dir) {
  if (!std::filesystem::is_directory(dir)) Fail("{}: not a folder (a run's output folder holds mesh.ply)", dir);
  for (const char* file : {"mesh.ply", "surface_voxels.ply"})
    if (!std::filesystem::exists(dir + "/" + file)) Fail("{}/{}: missing; is {} a run's output folder?", dir, file, dir);
  ViewData view;
  view.title = std::filesystem::path(dir).lexically_normal().filename().string();
  view.mesh = ReadPlyMesh(dir + "/mesh.ply");
  view.voxels = ReadPlyCloud(dir + "/surface_voxels.ply");
  MoveOrigin(view.voxels, view.mesh.origin);
  if (std::filesystem::exists(dir + "/metrics.json")) view.metrics = ReadJsonFile(dir + "/metrics.json");
  view.sparsification = SparsificationFromMetrics(view.metrics);
  if (std::filesystem::exists(dir + "/config.yaml")) ReadScales(dir + "/config.yaml", view);
  if (std::filesystem::exists(dir + "/trajectory.txt"))
    for (const StampedPose& pose : ReadTumTrajectory(dir + "/trajectory.txt"))
      view.trajectory.push_back((pose.T_world_frame.translation() - view.mesh.origin).cast<float>());
  return view;
}

ViewData ViewOfMap(const LoadedMap& map, const std::string& title, Mesh mesh, PointCloud voxels,
                   const MeshOptions& options) {
  ViewData view;
  view.title = title;
  view.mesh = std::move(mesh);
  view.voxels = std::move(voxels);
  view.mesh.origin = view.voxels.origin = map.info.origin.vector();
  view.voxel_size = map.tsdf.geometry().voxel_size();
  view.confidence_min = options.confidence_min;
  view.confidence_max = options.confidence_max;
  if (map.esdf) {
    view.esdf_slice = SampleEsdfSlice(*map.esdf, map.info.esdf.slice_height);  // as esdf_slice.png
    view.esdf_max_distance = map.info.esdf.max_distance;
  }
  view.metrics = {{"frames", map.info.frames},
                  {"map_origin", {view.mesh.origin.x(), view.mesh.origin.y(), view.mesh.origin.z()}},
                  {"map", {{"blocks", map.tsdf.size()}, {"mesh_triangles", view.mesh.triangles.size()},
                           {"surface_voxels", view.voxels.points.size()}}}};
  return view;
}

ViewData ViewOfMapFile(const std::string& path, const MeshOptions& options) {
  const LoadedMap map = LoadMap(path);
  MeshOptions grey = options;
  grey.color = MeshColor::kGrey;
  MeshOptions coloured = options;
  coloured.color = MeshColor::kConfidence;
  return ViewOfMap(map, std::filesystem::path(path).filename().string(), ExtractMesh(map.tsdf, grey),
                   ExtractSurfaceVoxels(map.tsdf, coloured), options);
}

}  // namespace confmap
