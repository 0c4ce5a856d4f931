#include "confmap/io/ply.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {
namespace {

template <typename T>
void Put(std::ostream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));  // x86/ARM little-endian hosts
}

void CheckSize(const std::string& path, const char* what, std::size_t size, std::size_t expected) {
  if (size != 0 && size != expected) Fail("{}: {} has {} entries for {} vertices", path, what, size, expected);
}

}  // namespace

void WritePly(const std::string& path, const Mesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  CheckSize(path, "normals", mesh.normals.size(), n);
  CheckSize(path, "colors", mesh.colors.size(), n);
  CheckSize(path, "confidence", mesh.confidence.size(), n);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment written by confmap\n";
    out << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (!mesh.normals.empty()) out << "property float nx\nproperty float ny\nproperty float nz\n";
    if (!mesh.colors.empty()) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (!mesh.confidence.empty()) out << "property float confidence\n";
    out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) Put<float>(out, mesh.vertices[i][k]);
      if (!mesh.normals.empty())
        for (int k = 0; k < 3; ++k) Put<float>(out, mesh.normals[i][k]);
      if (!mesh.colors.empty())
        for (int k = 0; k < 3; ++k) Put<uint8_t>(out, mesh.colors[i][k]);
      if (!mesh.confidence.empty()) Put<float>(out, mesh.confidence[i]);
    }
    for (const auto& t : mesh.triangles) {
      Put<uint8_t>(out, 3);
      for (int k = 0; k < 3; ++k) Put<int32_t>(out, t[k]);
    }
  });
}

void WritePly(const std::string& path, const PointCloud& cloud) {
  const std::size_t n = cloud.points.size();
  CheckSize(path, "colors", cloud.colors.size(), n);
  for (const auto& p : cloud.properties) CheckSize(path, p.name.c_str(), p.values.size(), n);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment written by confmap\n";
    out << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (!cloud.colors.empty()) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    for (const auto& p : cloud.properties) out << "property float " << p.name << "\n";
    out << "end_header\n";
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) Put<float>(out, cloud.points[i][k]);
      if (!cloud.colors.empty())
        for (int k = 0; k < 3; ++k) Put<uint8_t>(out, cloud.colors[i][k]);
      for (const auto& p : cloud.properties) Put<float>(out, p.values[i]);
    }
  });
}

namespace {

struct PlyProperty {
  std::string name, type, count_type;  // count_type set for lists
  bool is_list = false;
};
struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

std::size_t TypeSize(const std::string& path, const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32") return 4;
  if (type == "double" || type == "float64") return 8;
  Fail("{}: unknown PLY property type '{}'", path, type);
}

double ReadBinary(std::istream& in, const std::string& type) {
  char buf[8];
  const std::size_t size = TypeSize("", type);
  in.read(buf, static_cast<std::streamsize>(size));
  auto as = [&](auto v) { std::memcpy(&v, buf, sizeof(v)); return static_cast<double>(v); };
  if (type == "char" || type == "int8") return as(int8_t{});
  if (type == "uchar" || type == "uint8") return as(uint8_t{});
  if (type == "short" || type == "int16") return as(int16_t{});
  if (type == "ushort" || type == "uint16") return as(uint16_t{});
  if (type == "int" || type == "int32") return as(int32_t{});
  if (type == "uint" || type == "uint32") return as(uint32_t{});
  if (type == "float" || type == "float32") return as(float{});
  return as(double{});
}

}  // namespace

Mesh ReadPlyMesh(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("{}: cannot open PLY file", path);
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) Fail("{}: not a PLY file (no 'ply' magic)", path);
  std::string format;
  std::vector<PlyElement> elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      PlyElement e;
      words >> e.name >> e.count;
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) Fail("{}: property before any element", path);
      PlyProperty p;
      words >> p.type;
      if (p.type == "list") {
        p.is_list = true;
        words >> p.count_type >> p.type;
      }
      words >> p.name;
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  if (format != "binary_little_endian" && format != "ascii")
    Fail("{}: PLY format '{}' is not supported (binary_little_endian or ascii)", path, format);
  const bool ascii = format == "ascii";
  auto read_value = [&](const std::string& type) {
    if (ascii) {
      double v;
      in >> v;
      return v;
    }
    return ReadBinary(in, type);
  };
  Mesh mesh;
  for (const auto& element : elements) {
    for (std::size_t i = 0; i < element.count; ++i) {
      Eigen::Vector3f v = Eigen::Vector3f::Zero();
      for (const auto& p : element.properties) {
        if (p.is_list) {
          const int count = static_cast<int>(read_value(p.count_type));
          std::vector<int> ids(count);
          for (int k = 0; k < count; ++k) ids[k] = static_cast<int>(read_value(p.type));
          if (element.name == "face")
            for (int k = 1; k + 1 < count; ++k) mesh.triangles.emplace_back(ids[0], ids[k], ids[k + 1]);
          continue;
        }
        const double value = read_value(p.type);
        if (element.name == "vertex") {
          if (p.name == "x") v.x() = static_cast<float>(value);
          if (p.name == "y") v.y() = static_cast<float>(value);
          if (p.name == "z") v.z() = static_cast<float>(value);
        }
      }
      if (!in) Fail("{}: file ends inside element '{}' ({} of {})", path, element.name, i, element.count);
      if (element.name == "vertex") mesh.vertices.push_back(v);
    }
  }
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= static_cast<int>(mesh.vertices.size())) Fail("{}: face index {} out of range", path, t[k]);
  return mesh;
}

}  // namespace confmap
