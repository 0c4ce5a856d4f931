#include "confmap/io/ply.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("confmap_ply_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(Ply, MeshRoundTripsThroughBinaryFile) {
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, -2.5f}};
  mesh.colors = {Rgb{255, 0, 0}, Rgb{0, 255, 0}, Rgb{0, 0, 255}};
  mesh.confidence = {0.1f, 0.5f, 0.9f};
  mesh.triangles = {{0, 1, 2}};
  const std::string path = TempPath("mesh.ply");
  WritePly(path, mesh);
  const Mesh back = ReadPlyMesh(path);
  ASSERT_EQ(back.vertices.size(), 3u);
  EXPECT_FLOAT_EQ(back.vertices[2].z(), -2.5f);
  ASSERT_EQ(back.triangles.size(), 1u);
  EXPECT_EQ(back.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp-" + std::to_string(::getpid())));
}

TEST(Ply, ReadsAsciiQuadsAsTwoTriangles) {
  const std::string path = TempPath("quad.ply");
  std::ofstream(path) << "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
                         "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  const Mesh mesh = ReadPlyMesh(path);
  EXPECT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.triangles.size(), 2u);
}

TEST(Ply, TruncatedFileIsAnErrorNamingTheFile) {
  const std::string path = TempPath("short.ply");
  std::ofstream(path) << "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n"
                         "property float y\nproperty float z\nend_header\nabc";
  try {
    ReadPlyMesh(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

}  // namespace
}  // namespace confmap
