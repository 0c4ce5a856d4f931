#include "confmap/viz/view_page.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/viz/viewer_script.h"

namespace confmap {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    uint32_t word = 0;
    for (std::size_t k = 0; k < 3; ++k) word = (word << 8) | (k < n ? static_cast<uint8_t>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(word >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

// The page's binary blob: arrays appended at 4-byte offsets, each named in `arrays`.
struct Blob {
  std::string bytes;
  nlohmann::json arrays = nlohmann::json::object();

  template <class T>
  void Add(const std::string& name, const char* type, const std::vector<T>& values) {
    static_assert(sizeof(T) == 4, "the page's arrays are of 4-byte elements");
    arrays[name] = {{"type", type}, {"offset", bytes.size()}, {"length", values.size()}};
    bytes.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  void AddPoints(const std::string& name, const std::vector<Eigen::Vector3f>& points) {
    std::vector<float> xyz;
    xyz.reserve(3 * points.size());
    for (const Eigen::Vector3f& p : points) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
    Add(name, "f32", xyz);
  }
};

// Confidence for sorting, highest first: NaN (unknown) ranks last.
float SortKey(float confidence) { return std::isnan(confidence) ? -std::numeric_limits<float>::infinity() : confidence; }

float VertexConfidence(const Mesh& mesh, int v) { return mesh.confidence.empty() ? kNaN : mesh.confidence[v]; }

// Mesh arrays with triangles sorted by their mean vertex confidence, highest first.
void AddMesh(const Mesh& mesh, Blob& blob) {
  std::vector<float> triangle_confidence(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    triangle_confidence[t] =
        (VertexConfidence(mesh, tri[0]) + VertexConfidence(mesh, tri[1]) + VertexConfidence(mesh, tri[2])) / 3.0f;
  }
  std::vector<std::size_t> order(mesh.triangles.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return SortKey(triangle_confidence[a]) > SortKey(triangle_confidence[b]);
  });
  std::vector<uint32_t> indices;
  std::vector<float> sorted_confidence;
  indices.reserve(3 * order.size());
  for (std::size_t t : order) {
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(mesh.triangles[t][k]));
    sorted_confidence.push_back(triangle_confidence[t]);
  }
  std::vector<float> vertex_confidence(mesh.vertices.size(), kNaN);
  if (!mesh.confidence.empty()) vertex_confidence = mesh.confidence;
  blob.AddPoints("mesh_positions", mesh.vertices);
  blob.Add("mesh_confidence", "f32", vertex_confidence);
  blob.Add("mesh_indices", "u32", indices);
  blob.Add("triangle_confidence", "f32", sorted_confidence);
}

// The voxel property `name`, or NaN for each voxel where the cloud has none (older files).
std::vector<float> VoxelProperty(const PointCloud& voxels, const std::string& name) {
  for (const PointCloud::Property& p : voxels.properties)
    if (p.name == name) return p.values;
  return std::vector<float>(voxels.points.size(), kNaN);
}

// Voxel arrays sorted by confidence, highest first, thinned evenly along that order to `max`.
std::size_t AddVoxels(const PointCloud& voxels, std::size_t max, Blob& blob) {
  const std::vector<float> confidence = VoxelProperty(voxels, "confidence");
  std::vector<std::size_t> order(voxels.points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return SortKey(confidence[a]) > SortKey(confidence[b]); });
  if (order.size() > max) {
    std::vector<std::size_t> kept(max);
    for (std::size_t i = 0; i < max; ++i) kept[i] = order[i * order.size() / max];
    order.swap(kept);
  }
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i : order) points.push_back(voxels.points[i]);
  blob.AddPoints("voxel_positions", points);
  for (const char* name : {"confidence", "weight", "distance", "distance_std", "observations"}) {
    const std::vector<float> all = VoxelProperty(voxels, name);
    std::vector<float> sorted;
    sorted.reserve(order.size());
    for (std::size_t i : order) sorted.push_back(all[i]);
    blob.Add(std::string("voxel_") + name, "f32", sorted);
  }
  return order.size();
}

// The mesh, clustered on cells of 2, 4, 8 … voxels until it fits `max` triangles.
Mesh FitMesh(const Mesh& mesh, float voxel_size, std::size_t max, bool& decimated) {
  decimated = mesh.triangles.size() > max;
  if (!decimated) return mesh;
  Mesh fitted;
  float cell = voxel_size;
  do {
    cell *= 2.0f;
    fitted = ClusterVertices(mesh, cell);
  } while (fitted.triangles.size() > max && cell < 1e3f);
  return fitted;
}

// JSON for a <script> element. "</script" would end the element early, and "<!--" followed by
// "<script" would put the parser in the script data's escaped states, where "</script>" no longer
// ends it; a '<' appears in JSON only inside strings, so every one is written as the JSON escape
// \u003c, which no HTML parser state reads as a tag.
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

nlohmann::json EsdfMeta(const ViewData& data, Blob& blob) {
  blob.Add("esdf_slice", "f32", data.esdf_slice.values);
  if (data.esdf_slice.empty()) return nullptr;
  const EsdfSliceGrid& g = data.esdf_slice;
  return {{"nx", g.nx}, {"ny", g.ny}, {"x0", g.x0}, {"y0", g.y0}, {"cell", g.cell}, {"z", g.z},
          {"max_distance", data.esdf_max_distance}};
}

nlohmann::json SparsificationMeta(const std::optional<SparsificationPlot>& plot) {
  if (!plot) return nullptr;
  return {{"fractions", plot->fractions}, {"curve", plot->curve}, {"optimal", plot->optimal}, {"random", plot->random}};
}

}  // namespace

Mesh ClusterVertices(const Mesh& mesh, float cell) {
  struct Cluster {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    float confidence = 0;
    int count = 0;
    int id = -1;
  };
  auto key = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3f c = (p / cell).array().floor();
    return (static_cast<int64_t>(c.x()) * 73856093) ^ (static_cast<int64_t>(c.y()) * 19349663) ^
           (static_cast<int64_t>(c.z()) * 83492791);
  };
  std::unordered_map<int64_t, Cluster> clusters;
  std::vector<int> cluster_of(mesh.vertices.size());
  Mesh out;
  out.origin = mesh.origin;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    Cluster& c = clusters[key(mesh.vertices[v])];
    if (c.id < 0) c.id = static_cast<int>(out.vertices.size()), out.vertices.emplace_back();
    c.sum += mesh.vertices[v];
    c.confidence += VertexConfidence(mesh, static_cast<int>(v));
    ++c.count;
    cluster_of[v] = c.id;
  }
  out.confidence.resize(out.vertices.size());
  for (const auto& [k, c] : clusters) {
    out.vertices[c.id] = c.sum / static_cast<float>(c.count);
    out.confidence[c.id] = c.confidence / static_cast<float>(c.count);
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3i m(cluster_of[t[0]], cluster_of[t[1]], cluster_of[t[2]]);
    if (m[0] != m[1] && m[1] != m[2] && m[0] != m[2]) out.triangles.push_back(m);
  }
  return out;
}

void WriteViewPage(const std::string& path, const ViewData& data, const ViewPageOptions& options) {
  if (!ViewerAvailable()) Fail("{}: not written: {}", path, kNoViewerReason);
  bool decimated = false;
  const Mesh mesh = FitMesh(data.mesh, data.voxel_size, options.max_triangles, decimated);
  Blob blob;
  AddMesh(mesh, blob);
  const std::size_t voxels_shown = AddVoxels(data.voxels, options.max_voxels, blob);
  blob.AddPoints("trajectory", data.trajectory);
  const nlohmann::json meta = {
      {"format", 1},
      {"title", data.title},
      {"origin", {data.mesh.origin.x(), data.mesh.origin.y(), data.mesh.origin.z()}},
      {"voxel_size", data.voxel_size},
      {"confidence_scale", {{"min", data.confidence_min}, {"max", data.confidence_max}}},
      {"mesh",
       {{"vertices", mesh.vertices.size()}, {"triangles", mesh.triangles.size()},
        {"triangles_total", data.mesh.triangles.size()}, {"decimated", decimated}}},
      {"voxels", {{"count", voxels_shown}, {"count_total", data.voxels.points.size()}}},
      {"esdf_slice", EsdfMeta(data, blob)},
      {"metrics", data.metrics},
      {"sparsification", SparsificationMeta(data.sparsification)},
      {"arrays", blob.arrays}};
  const std::string script = ViewerScript();
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>confmap view - "
        << HtmlEscape(data.title) << "</title></head><body>\n"
        << "<pre id=\"confmap-status\">{\"ready\": false, \"errors\": [], \"triangles_shown\": 0, \"voxels_shown\": 0}</pre>\n"
        << "<script type=\"application/json\" id=\"confmap-meta\">" << ScriptSafe(meta.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) << "</script>\n"
        << "<script type=\"application/octet-stream\" id=\"confmap-data\">" << Base64(blob.bytes) << "</script>\n"
        << "<script>" << script << "</script>\n</body></html>\n";
  });
}

}  // namespace confmap
