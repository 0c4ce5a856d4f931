#include "confmap/io/ply.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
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

// The magic, the format and, for coordinates relative to a far origin, the origin as a comment
// that ReadPlyMesh reads back (no PLY property exists for a global shift; CloudCompare and PDAL
// users add the stated shift themselves).
void WriteHeaderStart(std::ostream& out, const Eigen::Vector3d& origin) {
  out << "ply\nformat binary_little_endian 1.0\ncomment written by confmap\n";
  if (origin != Eigen::Vector3d::Zero()) out << fmt::format("comment origin {} {} {}\n", origin.x(), origin.y(), origin.z());
}

}  // namespace

void WritePly(const std::string& path, const Mesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  CheckSize(path, "normals", mesh.normals.size(), n);
  CheckSize(path, "colors", mesh.colors.size(), n);
  CheckSize(path, "confidence", mesh.confidence.size(), n);
  WriteFileAtomically(path, [&](std::ostream& out) {
    WriteHeaderStart(out, mesh.origin);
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
    WriteHeaderStart(out, cloud.origin);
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

struct PlyHeader {
  std::vector<PlyElement> elements;
  bool ascii = false;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // from a `comment origin x y z` line
};

// The header after the 'ply' line, up to end_header; refuses unknown types, counts that are not
// digits, and formats other than binary_little_endian and ascii.
PlyHeader ReadPlyHeader(std::istream& in, const std::string& path) {
  std::string line, format;
  PlyHeader header;
  std::vector<PlyElement>& elements = header.elements;
  bool header_ended = false;
  int number = 1;
  while (!header_ended && std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      PlyElement e;
      std::string count;
      words >> e.name >> count;
      // Digits only: a negative or non-numeric count would wrap or parse as garbage.
      if (count.empty() || count.size() > 18 || count.find_first_not_of("0123456789") != std::string::npos)
        Fail("{}: line {}: element '{}' has no valid count ('{}')", path, number, e.name, count);
      e.count = std::stoull(count);
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) Fail("{}: line {}: property before any element", path, number);
      PlyProperty p;
      words >> p.type;
      if (p.type == "list") {
        p.is_list = true;
        words >> p.count_type >> p.type;
        TypeSize(path, p.count_type);
      }
      TypeSize(path, p.type);  // rejects unknown types
      words >> p.name;
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      header_ended = true;
    } else if (word == "comment" && (words >> word) && word == "origin") {
      Eigen::Vector3d& o = header.origin;
      if (!(words >> o.x() >> o.y() >> o.z()) || !o.allFinite())
        Fail("{}: line {}: 'comment origin' needs three finite coordinates in metres", path, number);
    }
  }
  if (!header_ended) Fail("{}: the header has no end_header line", path);
  if (format != "binary_little_endian" && format != "ascii")
    Fail("{}: PLY format '{}' is not supported (binary_little_endian or ascii)", path, format);
  header.ascii = format == "ascii";
  return header;
}

// Every row takes at least this many bytes (binary: its scalars and list counts; ASCII: a digit
// a value), so a count the file cannot hold is refused before anything is read.
void CheckElementsFit(const PlyHeader& header, std::size_t body_bytes, std::size_t file_size, const std::string& path) {
  std::size_t needed = 0;
  for (const auto& element : header.elements) {
    std::size_t row = 0;
    for (const auto& p : element.properties)
      row += header.ascii ? 1 : TypeSize(path, p.is_list ? p.count_type : p.type);
    if (row > 0 && element.count > body_bytes / row)
      Fail("{}: element '{}' declares {} rows, more than the file's {} bytes can hold", path, element.name,
           element.count, file_size);
    needed += row * element.count;
  }
  if (needed > body_bytes)
    Fail("{}: the elements need at least {} bytes after the header, the file has {}", path, needed, body_bytes);
}

// The rows after the header: vertices' x, y, z, their other scalar properties, and faces' index
// lists (fanned into triangles); every other property is read and dropped.
class PlyBodyReader {
 public:
  PlyBodyReader(std::istream& in, const PlyHeader& header, std::size_t file_size, const std::string& path)
      : in_(in), ascii_(header.ascii), file_size_(file_size), path_(path) {}

  // `vertex_properties` (if given) receives every scalar vertex property but x, y, z, in header order.
  void ReadElement(const PlyElement& element, Mesh& mesh, std::vector<PointCloud::Property>* vertex_properties = nullptr) {
    if (element.properties.empty()) return;  // rows of nothing: nothing to read
    const bool vertex = element.name == "vertex";
    std::vector<PointCloud::Property*> slots(element.properties.size(), nullptr);
    const std::size_t first = vertex_properties ? vertex_properties->size() : 0;
    for (std::size_t k = 0; vertex && vertex_properties && k < element.properties.size(); ++k) {
      const PlyProperty& p = element.properties[k];
      if (p.is_list || p.name == "x" || p.name == "y" || p.name == "z") continue;
      vertex_properties->push_back({p.name, {}});
    }
    for (std::size_t k = 0, next = first; vertex && vertex_properties && k < element.properties.size(); ++k) {
      const PlyProperty& p = element.properties[k];
      if (!(p.is_list || p.name == "x" || p.name == "y" || p.name == "z")) slots[k] = &(*vertex_properties)[next++];
    }
    for (std::size_t i = 0; i < element.count; ++i) {
      Eigen::Vector3f v = Eigen::Vector3f::Zero();
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& p = element.properties[k];
        if (p.is_list) {
          ReadList(p, element, i, mesh);
          continue;
        }
        const double value = ReadValue(p.type);
        if (vertex) {
          if (p.name == "x") v.x() = static_cast<float>(value);
          if (p.name == "y") v.y() = static_cast<float>(value);
          if (p.name == "z") v.z() = static_cast<float>(value);
          if (slots[k]) slots[k]->values.push_back(static_cast<float>(value));
        }
      }
      if (!in_) Fail("{}: file ends inside element '{}' ({} of {})", path_, element.name, i, element.count);
      if (vertex) {
        if (!v.allFinite()) Fail("{}: vertex {} is not finite ({}, {}, {})", path_, i, v.x(), v.y(), v.z());
        mesh.vertices.push_back(v);
      }
    }
  }

 private:
  void ReadList(const PlyProperty& p, const PlyElement& element, std::size_t row, Mesh& mesh) {
    const int count = ReadInt(p.count_type, "list length", element.name, row);
    if (static_cast<std::size_t>(count) * (ascii_ ? 1 : TypeSize(path_, p.type)) > file_size_)
      Fail("{}: element '{}' row {}: a list of {} entries is longer than the file", path_, element.name, row, count);
    std::vector<int> ids(count);
    for (int k = 0; k < count; ++k) ids[k] = ReadInt(p.type, "index", element.name, row);
    if (element.name == "face")
      for (int k = 1; k + 1 < count; ++k) mesh.triangles.emplace_back(ids[0], ids[k], ids[k + 1]);
  }

  double ReadValue(const std::string& type) {
    if (!ascii_) return ReadBinary(in_, type);
    std::string token;
    if (!(in_ >> token)) return 0.0;  // the caller reports where the file ended
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') Fail("{}: '{}' is not a number", path_, token);
    return v;
  }

  // A count or an index as an int: finite, integral and in range, or an error (a cast would be
  // undefined behaviour).
  int ReadInt(const std::string& type, const char* what, const std::string& element, std::size_t row) {
    const double v = ReadValue(type);
    if (!in_) Fail("{}: file ends inside element '{}' ({} of its rows read)", path_, element, row);
    if (!(v >= 0 && v <= 2147483647.0) || v != std::floor(v))
      Fail("{}: element '{}' row {}: {} {} is not a non-negative integer", path_, element, row, what, v);
    return static_cast<int>(v);
  }

  std::istream& in_;
  const bool ascii_;
  const std::size_t file_size_;
  const std::string& path_;
};

}  // namespace

namespace {

// Vertices, faces and the vertices' other scalar properties of a PLY file.
Mesh ReadPly(const std::string& path, std::vector<PointCloud::Property>& vertex_properties) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) Fail("{}: cannot open PLY file", path);
  const auto file_size = static_cast<std::size_t>(std::filesystem::file_size(path));
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) Fail("{}: not a PLY file (no 'ply' magic)", path);
  const PlyHeader header = ReadPlyHeader(in, path);
  CheckElementsFit(header, file_size - static_cast<std::size_t>(in.tellg()), file_size, path);
  Mesh mesh;
  mesh.origin = header.origin;
  PlyBodyReader body(in, header, file_size, path);
  for (const auto& element : header.elements) body.ReadElement(element, mesh, &vertex_properties);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= static_cast<int>(mesh.vertices.size())) Fail("{}: face index {} out of range", path, t[k]);
  return mesh;
}

// The property `name` taken out of `properties`, or empty.
std::vector<float> TakeProperty(std::vector<PointCloud::Property>& properties, const std::string& name) {
  for (auto it = properties.begin(); it != properties.end(); ++it)
    if (it->name == name) {
      std::vector<float> values = std::move(it->values);
      properties.erase(it);
      return values;
    }
  return {};
}

}  // namespace

Mesh ReadPlyMesh(const std::string& path) {
  std::vector<PointCloud::Property> properties;
  Mesh mesh = ReadPly(path, properties);
  mesh.confidence = TakeProperty(properties, "confidence");
  return mesh;
}

PointCloud ReadPlyCloud(const std::string& path) {
  std::vector<PointCloud::Property> properties;
  Mesh mesh = ReadPly(path, properties);
  PointCloud cloud;
  cloud.origin = mesh.origin;
  cloud.points = std::move(mesh.vertices);
  const std::vector<float> r = TakeProperty(properties, "red"), g = TakeProperty(properties, "green"),
                           b = TakeProperty(properties, "blue");
  if (!r.empty() && !g.empty() && !b.empty())
    for (std::size_t i = 0; i < cloud.points.size(); ++i)
      cloud.colors.push_back({static_cast<uint8_t>(r[i]), static_cast<uint8_t>(g[i]), static_cast<uint8_t>(b[i])});
  for (const char* normal : {"nx", "ny", "nz"}) TakeProperty(properties, normal);
  cloud.properties = std::move(properties);
  return cloud;
}

}  // namespace confmap
