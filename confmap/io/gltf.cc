#include "confmap/io/gltf.h"

#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"

namespace confmap {
namespace {

constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// The BIN chunk and the JSON that describes it, grown one accessor at a time.
struct GltfBuilder {
  std::string bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

  // Appends `bytes` as a buffer view (4-byte aligned) with one accessor; returns the accessor's index.
  int Add(const void* data, std::size_t bytes, int target, nlohmann::json accessor) {
    bin.append(reinterpret_cast<const char*>(data), bytes);
    const std::size_t offset = bin.size() - bytes;
    bin.resize((bin.size() + 3) / 4 * 4, '\0');
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}, {"target", target}});
    accessor["bufferView"] = views.size() - 1;
    accessors.push_back(accessor);
    return static_cast<int>(accessors.size()) - 1;
  }
};

int AddPositions(GltfBuilder& b, const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const auto& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  return b.Add(points.data(), points.size() * sizeof(Eigen::Vector3f), kArrayBuffer,
               {{"componentType", kFloat}, {"count", points.size()}, {"type", "VEC3"},
                {"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}});
}

void CheckMesh(const std::string& path, const Mesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  auto check = [&](const char* what, std::size_t size) {
    if (size != 0 && size != n) Fail("{}: {} has {} entries for {} vertices", path, what, size, n);
  };
  check("normals", mesh.normals.size());
  check("colors", mesh.colors.size());
  check("confidence", mesh.confidence.size());
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= n) Fail("{}: triangle index {} out of range", path, t[k]);
}

// The JSON chunk padded with spaces and the BIN chunk with zeros, as the container requires.
void WriteContainer(std::ostream& out, std::string json, std::string bin) {
  json.resize((json.size() + 3) / 4 * 4, ' ');
  bin.resize((bin.size() + 3) / 4 * 4, '\0');
  auto u32 = [&](uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  u32(static_cast<uint32_t>(json.size()));
  u32(0x4E4F534A);  // "JSON"
  out.write(json.data(), static_cast<std::streamsize>(json.size()));
  if (bin.empty()) return;
  u32(static_cast<uint32_t>(bin.size()));
  u32(0x004E4942);  // "BIN\0"
  out.write(bin.data(), static_cast<std::streamsize>(bin.size()));
}

}  // namespace

void WriteGlb(const std::string& path, const Mesh& mesh) {
  CheckMesh(path, mesh);
  GltfBuilder b;
  nlohmann::json attributes = nlohmann::json::object();
  nlohmann::json primitive = {{"mode", 4}, {"material", 0}};
  if (!mesh.vertices.empty() && !mesh.triangles.empty()) {
    attributes["POSITION"] = AddPositions(b, mesh.vertices);
    if (!mesh.normals.empty()) {
      std::vector<Eigen::Vector3f> unit(mesh.normals.size());
      for (std::size_t i = 0; i < unit.size(); ++i) {
        const float norm = mesh.normals[i].norm();
        unit[i] = norm > 0 ? Eigen::Vector3f(mesh.normals[i] / norm) : Eigen::Vector3f::UnitZ();
      }
      attributes["NORMAL"] = b.Add(unit.data(), unit.size() * sizeof(Eigen::Vector3f), kArrayBuffer,
                                   {{"componentType", kFloat}, {"count", unit.size()}, {"type", "VEC3"}});
    }
    if (!mesh.colors.empty()) {
      std::vector<uint8_t> rgba;
      for (const Rgb& c : mesh.colors) rgba.insert(rgba.end(), {c[0], c[1], c[2], 255});
      attributes["COLOR_0"] = b.Add(rgba.data(), rgba.size(), kArrayBuffer,
                                    {{"componentType", kUnsignedByte}, {"normalized", true},
                                     {"count", mesh.colors.size()}, {"type", "VEC4"}});
    }
    if (!mesh.confidence.empty())
      attributes["_CONFIDENCE"] = b.Add(mesh.confidence.data(), mesh.confidence.size() * sizeof(float), kArrayBuffer,
                                        {{"componentType", kFloat}, {"count", mesh.confidence.size()}, {"type", "SCALAR"}});
    std::vector<uint32_t> indices;
    for (const Eigen::Vector3i& t : mesh.triangles) indices.insert(indices.end(), {uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
    primitive["indices"] = b.Add(indices.data(), indices.size() * 4, kElementArrayBuffer,
                                 {{"componentType", kUnsignedInt}, {"count", indices.size()}, {"type", "SCALAR"}});
  }
  primitive["attributes"] = attributes;
  nlohmann::json gltf = {
      {"asset", {{"version", "2.0"}, {"generator", "confmap"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      // −90° about x: confmap's +Z up becomes glTF's +Y up.
      {"nodes", {{{"name", "map"}, {"rotation", {-0.70710678, 0.0, 0.0, 0.70710678}}, {"mesh", 0},
                  {"extras", {{"origin", {mesh.origin.x(), mesh.origin.y(), mesh.origin.z()}}, {"up", "+Z"}}}}}},
      {"materials", {{{"name", "confidence"}, {"doubleSided", true},
                      {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}}}}};
  if (attributes.contains("POSITION")) {
    gltf["meshes"] = {{{"name", "map"}, {"primitives", {primitive}}}};
    gltf["buffers"] = {{{"byteLength", (b.bin.size() + 3) / 4 * 4}}};
    gltf["bufferViews"] = b.views;
    gltf["accessors"] = b.accessors;
  } else {
    gltf["nodes"][0].erase("mesh");  // an empty map: a scene with no mesh is valid, an empty primitive is not
  }
  WriteFileAtomically(path, [&](std::ostream& out) { WriteContainer(out, gltf.dump(), b.bin); });
}

}  // namespace confmap
