#include "confmap/jobs/map_tools.h"

#include <cmath>
#include <cstring>
#include <filesystem>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/timer.h"
#include "confmap/io/map_file.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/view_outputs.h"
#include "confmap/tsdf/weighting.h"
#include "confmap/viz/map_render.h"

namespace confmap {
namespace {

// YAML options as JSON, numbers and booleans typed.
nlohmann::json ToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& kv : node) out[kv.first.as<std::string>()] = ToJson(kv.second);
    return out;
  }
  const std::string text = node.as<std::string>();
  if (text == "true" || text == "false") return text == "true";
  char* end = nullptr;
  const double number = std::strtod(text.c_str(), &end);
  if (!text.empty() && end && *end == '\0') return number;
  return text;
}

}  // namespace

nlohmann::json MeshMap(const MeshMapOptions& options, const std::string& out_dir) {
  if (options.map.empty()) Fail("--map: a map file is required");
  if (options.render_width < 64 || options.render_width > 16384)
    Fail("render_width: must be in [64, 16384], got {}", options.render_width);
  const LoadedMap map = LoadMap(options.map);
  Timer timer;
  MeshOptions grey = options.mesh;
  grey.color = MeshColor::kGrey;
  Mesh mesh = ExtractMesh(map.tsdf, grey);
  const double mesh_ms = 1e3 * timer.Seconds();
  MeshOptions coloured = options.mesh;
  coloured.color = MeshColor::kConfidence;
  PointCloud voxels = ExtractSurfaceVoxels(map.tsdf, coloured);
  mesh.origin = voxels.origin = map.info.origin.vector();
  const OutputFolder folder(out_dir);
  WritePly(out_dir + "/mesh.ply", mesh);
  WriteConfidenceGlb(out_dir + "/mesh.glb", mesh, options.mesh.confidence_min, options.mesh.confidence_max);
  WritePly(out_dir + "/surface_voxels.ply", voxels);
  WritePictures(out_dir, mesh, voxels, std::nullopt,
                {options.render_width, options.mesh.confidence_min, options.mesh.confidence_max});
  ViewData view = ViewOfMap(map, std::filesystem::path(options.map).filename().string(), mesh, voxels, options.mesh);
  if (!WriteView(out_dir, view)) RemoveStaleOutputs(out_dir, {"view.html"});
  MeshMapOptions echoed = options;
  WriteTextFileAtomically(out_dir + "/config.yaml", OptionsToYaml(echoed));
  const nlohmann::json metrics = {{"map", options.map},
                                  {"blocks", map.tsdf.size()},
                                  {"mesh_vertices", mesh.vertices.size()},
                                  {"mesh_triangles", mesh.triangles.size()},
                                  {"surface_voxels", voxels.points.size()},
                                  {"mesh_ms", mesh_ms}};
  WriteTextFileAtomically(out_dir + "/metrics.json", JsonFileText(metrics));
  return metrics;
}

nlohmann::json MapInfo(const std::string& path) {
  LoadedMap map = LoadMap(path);
  const GridGeometry& g = map.tsdf.geometry();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = Eigen::Vector3f::Constant(-INFINITY);
  std::vector<std::size_t> histogram(10, 0), std_histogram(6, 0), observation_histogram(6, 0);
  std::size_t observed = 0, free_marks = 0, unknown_statistics = 0;
  const float truncation = map.info.tsdf.TruncationDistance();
  for (const BlockIndex& index : map.tsdf.SortedIndices()) {
    const Eigen::Vector3f origin = g.BlockOrigin(index);
    lo = lo.cwiseMin(origin);
    hi = hi.cwiseMax(origin + Eigen::Vector3f::Constant(g.block_size()));
    for (const TsdfVoxel& v : *map.tsdf.Find(index)) {
      if (v.free_space) ++free_marks;
      if (!(v.weight > 0) || v.free_space) continue;
      ++observed;
      const int bin = std::clamp(static_cast<int>(std::floor(v.confidence * 10.0f)), 0, 9);
      ++histogram[bin];
      if (std::isnan(v.distance_variance) || v.observations == 0) {
        ++unknown_statistics;
        continue;
      }
      // Distance spread in tenths of τ: [0, 0.1τ) … [0.5τ, ∞); observations 1, 2, 3–4, 5–8, 9–16, 17+.
      ++std_histogram[std::min(5, static_cast<int>(std::sqrt(v.distance_variance) / truncation * 10.0f))];
      int o_bin = 0;
      for (int n = v.observations - 1; n > 0 && o_bin < 5; n >>= 1) ++o_bin;
      ++observation_histogram[o_bin];
    }
  }
  const double mib = 1.0 / (1024.0 * 1024.0);
  const double tsdf_mb = map.tsdf.size() * g.voxels_per_block() * TsdfLayer::BytesPerVoxel() * mib;
  const double esdf_mb = map.esdf ? map.esdf->size() * g.voxels_per_block() * EsdfLayer::BytesPerVoxel() * mib : 0.0;
  nlohmann::json extent = nullptr;
  if (map.tsdf.size() > 0)
    extent = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
  MapFileInfo info = map.info;
  return {{"map", path},
          {"format_version", map.format_version},
          {"frames", info.frames},
          {"last_time", info.last_time},
          {"voxel_size", g.voxel_size()},
          {"voxels_per_side", g.voxels_per_side()},
          {"tsdf_blocks", map.tsdf.size()},
          {"esdf_blocks", map.esdf ? map.esdf->size() : 0},
          {"origin", {info.origin.x, info.origin.y, info.origin.z}},
          {"extent_m", extent},
          {"memory_mb", {{"tsdf", tsdf_mb}, {"esdf", esdf_mb}}},
          {"observed_voxels", observed},
          {"free_space_marks", free_marks},
          {"confidence_histogram", {{"bins", "[0, 0.1) … [0.9, 1]"}, {"counts", histogram}}},
          {"distance_std_histogram",
           {{"bins", "[0, 0.1) … [0.4, 0.5), [0.5, ∞) times the truncation"}, {"counts", std_histogram}}},
          {"observations_histogram", {{"bins", "1, 2, 3-4, 5-8, 9-16, 17+"}, {"counts", observation_histogram}}},
          {"voxels_without_statistics", unknown_statistics},
          {"options", ToJson(YAML::Load(OptionsToYaml(info)))}};
}

namespace {

// Whether two paths name one file (after links and `..`); false when either does not exist.
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

// The whole blocks by which B's grid sits from A's: their origins must differ by whole blocks
// (automatic origins are rounded to them), or B's voxels would fall between A's.
BlockIndex OriginShift(const LoadedMap& a, const std::string& a_path, const LoadedMap& b, const std::string& b_path) {
  const Eigen::Vector3d blocks = (b.info.origin.vector() - a.info.origin.vector()) / a.tsdf.geometry().block_size();
  const Eigen::Vector3d whole = blocks.array().round();
  if ((blocks - whole).cwiseAbs().maxCoeff() > 1e-3 || whole.cwiseAbs().maxCoeff() > a.tsdf.geometry().MaxBlockIndex())
    Fail("{}: its origin ({}, {}, {}) lies {} m from {}'s ({}, {}, {}), not a whole number of {} m blocks; maps merge "
         "only on one grid", b_path, b.info.origin.x, b.info.origin.y, b.info.origin.z,
         (b.info.origin.vector() - a.info.origin.vector()).norm(), a_path, a.info.origin.x, a.info.origin.y,
         a.info.origin.z, a.tsdf.geometry().block_size());
  return {static_cast<int>(whole.x()), static_cast<int>(whole.y()), static_cast<int>(whole.z())};
}

// Whether two loaded maps hold the same voxels at the same place: a copy of one map under another
// name, which merged with the original would count every observation twice.
bool SameContent(const LoadedMap& a, const LoadedMap& b) {
  if (a.info.origin != b.info.origin || a.tsdf.size() != b.tsdf.size() ||
      a.tsdf.geometry().voxels_per_block() != b.tsdf.geometry().voxels_per_block() ||
      a.tsdf.geometry().voxel_size() != b.tsdf.geometry().voxel_size())
    return false;
  const std::size_t bytes = a.tsdf.geometry().voxels_per_block() * sizeof(TsdfVoxel);
  for (const BlockIndex& index : a.tsdf.SortedIndices()) {
    const TsdfBlock* other = b.tsdf.Find(index);
    if (!other || std::memcmp(a.tsdf.Find(index)->begin(), other->begin(), bytes) != 0) return false;
  }
  return true;
}

}  // namespace

// Fuses every observed voxel of `from` into `into`; returns how many both had observed.
std::size_t MergeBlock(const TsdfBlock& from, TsdfBlock& into, const TsdfOptions& o) {
  std::size_t shared = 0;
  for (int i = 0; i < static_cast<int>(from.end() - from.begin()); ++i) {
    const TsdfVoxel& v = from.voxel(i);
    TsdfVoxel& w = into.voxel(i);
    if (!(v.weight > 0)) continue;
    if (v.free_space) {  // a mark only fills what a never saw
      if (!(w.weight > 0)) w = v;
      continue;
    }
    if (w.free_space) w = TsdfVoxel{};
    shared += w.weight > 0;
    FuseVoxel(w, o.weight_update, o.max_weight, v.distance, v.weight, v.confidence, v.intensity, v.distance_variance,
              v.observations);
  }
  return shared;
}

nlohmann::json MergeMaps(const std::string& a_path, const std::string& b_path, const std::string& out) {
  if (out.empty()) Fail("--out: a map file to write is required");
  // One dive's map merged with itself would count every observation twice, and writing over an
  // input would lose it if the merge failed half-way.
  if (SameFile(a_path, b_path)) Fail("{} and {}: the same map twice; merge two different maps", a_path, b_path);
  for (const std::string& input : {a_path, b_path})
    if (SameFile(out, input)) Fail("--out {}: is the input {}; write the merged map to a new file", out, input);
  LoadedMap a = LoadMap(a_path);
  const LoadedMap b = LoadMap(b_path);
  if (SameContent(a, b))
    Fail("{} and {}: the same map twice (their voxels are identical); merge two different maps", a_path, b_path);
  const GridGeometry& ga = a.tsdf.geometry();
  const GridGeometry& gb = b.tsdf.geometry();
  if (ga.voxel_size() != gb.voxel_size() || ga.voxels_per_side() != gb.voxels_per_side())
    Fail("{}: voxel size {} m and {} voxels per block side differ from {}'s {} m and {}; maps merge only on one grid",
         b_path, gb.voxel_size(), gb.voxels_per_side(), a_path, ga.voxel_size(), ga.voxels_per_side());
  const TsdfOptions& o = a.info.tsdf;
  if (b.info.tsdf.weight_update != o.weight_update)
    Fail("{}: weight update '{}' differs from {}'s '{}'; merged voxels would follow neither", b_path,
         EnumToString(b.info.tsdf.weight_update), a_path, EnumToString(o.weight_update));
  const BlockIndex shift = OriginShift(a, a_path, b, b_path);
  std::size_t shared = 0, added = 0;
  for (const BlockIndex& b_index : b.tsdf.SortedIndices()) {
    const BlockIndex index{b_index.x + shift.x, b_index.y + shift.y, b_index.z + shift.z};
    if (!ga.InRange(index))
      Fail("{}: block ({}, {}, {}) lies beyond the {:.0f} m from {}'s origin that a map can hold", b_path, b_index.x,
           b_index.y, b_index.z, ga.Reach(), a_path);
    const bool existed = a.tsdf.Find(index) != nullptr;
    TsdfBlock& into = a.tsdf.Allocate(index);
    added += !existed;
    shared += MergeBlock(*b.tsdf.Find(b_index), into, o);
    FinishBlockUpdate(into);
  }
  std::optional<EsdfLayer> esdf;
  if (a.info.esdf.enabled) {
    esdf.emplace(ga);
    EsdfIntegrator(a.info.esdf).UpdateAll(a.tsdf, *esdf);
  }
  MapFileInfo info = a.info;
  info.frames = a.info.frames + b.info.frames;
  info.last_time = std::max(a.info.last_time, b.info.last_time);
  SaveMap(out, a.tsdf, esdf ? &*esdf : nullptr, info);
  return {{"a", a_path},
          {"b", b_path},
          {"out", out},
          {"blocks", a.tsdf.size()},
          {"blocks_added_from_b", added},
          {"voxels_seen_in_both", shared},
          {"frames", info.frames}};
}

}  // namespace confmap
