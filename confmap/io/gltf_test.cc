#include "confmap/io/gltf.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "confmap/core/error.h"

namespace confmap {
namespace {

// The container read back by the layout of the glTF 2.0 specification, section 4.4.
struct Glb {
  uint32_t magic = 0, version = 0, length = 0;
  nlohmann::json json;
  std::string bin, file;

  explicit Glb(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    file = s.str();
    std::memcpy(&magic, file.data(), 4);
    std::memcpy(&version, file.data() + 4, 4);
    std::memcpy(&length, file.data() + 8, 4);
    uint32_t json_length = 0, json_type = 0;
    std::memcpy(&json_length, file.data() + 12, 4);
    std::memcpy(&json_type, file.data() + 16, 4);
    EXPECT_EQ(json_type, 0x4E4F534Au);
    json = nlohmann::json::parse(file.substr(20, json_length));
    const std::size_t bin_at = 20 + json_length;
    if (bin_at < file.size()) {
      uint32_t bin_length = 0;
      std::memcpy(&bin_length, file.data() + bin_at, 4);
      bin = file.substr(bin_at + 8, bin_length);
    }
  }
  // The accessor's bytes as floats (the tests' attributes are all float).
  std::vector<float> Floats(int accessor) const {
    const nlohmann::json& a = json["accessors"][accessor];
    const nlohmann::json& view = json["bufferViews"][a["bufferView"].get<int>()];
    std::vector<float> out(view["byteLength"].get<std::size_t>() / 4);
    std::memcpy(out.data(), bin.data() + view["byteOffset"].get<std::size_t>(), out.size() * 4);
    return out;
  }
};

Mesh Triangle() {
  Mesh mesh;
  mesh.origin = Eigen::Vector3d(500000.25, 4000000.5, -12.0);
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0.5f}};
  mesh.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
  mesh.confidence = {0.1f, 0.5f, 0.9f};
  mesh.triangles = {{0, 1, 2}};
  return mesh;
}

TEST(Glb, TheContainerAndAccessorsFollowTheSpecification) {
  const std::string path = testing::TempDir() + "/triangle.glb";
  WriteGlb(path, Triangle());
  const Glb glb(path);
  EXPECT_EQ(glb.magic, 0x46546C67u);  // "glTF"
  EXPECT_EQ(glb.version, 2u);
  EXPECT_EQ(glb.length, glb.file.size());
  EXPECT_EQ(glb.file.size() % 4, 0u);
  EXPECT_EQ(glb.json["asset"]["version"], "2.0");
  const nlohmann::json& attributes = glb.json["meshes"][0]["primitives"][0]["attributes"];
  const int position = attributes["POSITION"].get<int>();
  EXPECT_EQ(glb.json["accessors"][position]["count"], 3);
  EXPECT_EQ(glb.json["accessors"][position]["max"], nlohmann::json({1.0, 2.0, 0.5}));
  EXPECT_EQ(glb.json["accessors"][position]["min"], nlohmann::json({0.0, 0.0, 0.0}));
  EXPECT_EQ(glb.Floats(position)[7], 2.0f);  // vertex 2's y
  EXPECT_EQ(glb.Floats(attributes["_CONFIDENCE"].get<int>()), std::vector<float>({0.1f, 0.5f, 0.9f}));
  EXPECT_TRUE(glb.json["accessors"][attributes["COLOR_0"].get<int>()]["normalized"].get<bool>());
  EXPECT_FALSE(attributes.contains("NORMAL"));  // the mesh has none
  // The far origin is kept in double in the extras, not folded into float coordinates.
  EXPECT_EQ(glb.json["nodes"][0]["extras"]["origin"], nlohmann::json({500000.25, 4000000.5, -12.0}));
  for (const nlohmann::json& view : glb.json["bufferViews"]) EXPECT_EQ(view["byteOffset"].get<int>() % 4, 0);
}

TEST(Glb, AnEmptyMapIsAValidSceneWithNoMesh) {
  const std::string path = testing::TempDir() + "/empty.glb";
  WriteGlb(path, Mesh());
  const Glb glb(path);
  EXPECT_EQ(glb.length, glb.file.size());
  EXPECT_FALSE(glb.json.contains("meshes"));
  EXPECT_FALSE(glb.json["nodes"][0].contains("mesh"));
}

TEST(Glb, AnIndexOutOfRangeIsRefusedNamingTheFile) {
  Mesh mesh = Triangle();
  mesh.triangles.push_back({0, 1, 7});
  EXPECT_THROW(
      {
        try {
          WriteGlb("/tmp/bad_index.glb", mesh);
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "/tmp/bad_index.glb: triangle index 7 out of range");
          throw;
        }
      },
      Error);
}

}  // namespace
}  // namespace confmap
