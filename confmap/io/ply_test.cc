#include "confmap/io/ply.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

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

TEST(Ply, ACloudRoundTripsWithItsColoursPropertiesAndOrigin) {
  PointCloud cloud;
  cloud.origin = Eigen::Vector3d(350000.5, 5800000.25, -20.0);
  cloud.points = {{0.05f, 0.15f, 0.25f}, {1.0f, 2.0f, 3.0f}};
  cloud.colors = {Rgb{10, 20, 30}, Rgb{200, 100, 0}};
  cloud.properties = {{"confidence", {0.25f, 0.75f}}, {"distance_std", {NAN, 0.004f}}, {"observations", {3, 12}}};
  const std::string path = TempPath("cloud.ply");
  WritePly(path, cloud);
  const PointCloud back = ReadPlyCloud(path);
  EXPECT_EQ(back.origin, cloud.origin);
  ASSERT_EQ(back.points.size(), 2u);
  EXPECT_EQ(back.points[1], cloud.points[1]);
  EXPECT_EQ(back.colors, cloud.colors);
  ASSERT_EQ(back.properties.size(), 3u);  // red, green and blue became colours
  EXPECT_EQ(back.properties[0].name, "confidence");
  EXPECT_EQ(back.properties[0].values, cloud.properties[0].values);
  EXPECT_TRUE(std::isnan(back.properties[1].values[0]));
  EXPECT_EQ(back.properties[2].values[1], 12.0f);
  // The same file read as a mesh: its confidence, no colours asked for.
  EXPECT_EQ(ReadPlyMesh(path).confidence, cloud.properties[0].values);
  std::filesystem::remove(path);
}

TEST(Ply, AFarOriginIsStatedInTheHeaderAndReadBack) {
  // UTM coordinates: float vertices near a stated origin, which comes back to the bit; the file
  // of a mesh at origin zero states none (MeshLab and CloudCompare see plain world coordinates).
  Mesh mesh;
  mesh.origin = {512345.125, 5123456.0625, -37.5};
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  const std::string path = TempPath("far.ply");
  WritePly(path, mesh);
  EXPECT_EQ(ReadPlyMesh(path).origin, mesh.origin);
  std::ifstream in(path, std::ios::binary);
  std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(header.find("comment origin 512345.125 5123456.0625 -37.5\n"), std::string::npos);
  PointCloud cloud;
  cloud.origin = mesh.origin;
  cloud.points = mesh.vertices;
  WritePly(path, cloud);
  EXPECT_EQ(ReadPlyMesh(path).origin, mesh.origin);
  mesh.origin.setZero();
  WritePly(path, mesh);
  in = std::ifstream(path, std::ios::binary);
  header.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(header.find("comment origin"), std::string::npos);
  // A stated origin that is not three finite numbers is refused by line.
  std::ofstream(path) << "ply\nformat ascii 1.0\ncomment origin 1 nan 2\nelement vertex 0\nproperty float x\n"
                         "property float y\nproperty float z\nend_header\n";
  try {
    ReadPlyMesh(path);
    ADD_FAILURE() << "read a NaN origin";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: 'comment origin' needs three finite coordinates"), std::string::npos)
        << e.what();
  }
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

std::string PlyError(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path, std::ios::binary) << text;
  try {
    ReadPlyMesh(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// Headers and counts that would hang, allocate gigabytes or cast out of range are refused with
// the file named, before the data is read.
TEST(Ply, BadHeadersAndCountsAreRefusedNamingTheFile) {
  const std::string head = "ply\nformat ascii 1.0\n";
  EXPECT_NE(PlyError("a.ply", head + "element junk 18446744073709551615\nend_header\n").find("a.ply"), std::string::npos);
  EXPECT_NE(PlyError("b.ply", head + "element vertex 5000000000\nproperty float x\nend_header\n1\n")
                .find("b.ply: element 'vertex' declares 5000000000 rows, more than"),
            std::string::npos);
  EXPECT_NE(PlyError("c.ply", head + "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n")
                .find("c.ply: the header has no end_header line"),
            std::string::npos);
  EXPECT_NE(PlyError("d.ply", head + "element vertex -3\nproperty float x\nend_header\n")
                .find("d.ply: line 3: element 'vertex' has no valid count"),
            std::string::npos);
  EXPECT_NE(PlyError("e.ply", head + "element vertex 1\nproperty quad x\nend_header\n1\n")
                .find("e.ply: unknown PLY property type 'quad'"),
            std::string::npos);
  const std::string vertices = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  EXPECT_NE(PlyError("f.ply", head + vertices + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                                 "0 0 0\n1 0 0\n0 1 0\n2000000000 0 1 2\n")
                .find("f.ply: element 'face' row 0: a list of 2000000000 entries is longer than the file"),
            std::string::npos);
  EXPECT_NE(PlyError("g.ply", head + vertices + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                                 "0 0 0\n1 0 0\n0 1 0\n3 0 1 1e20\n")
                .find("g.ply: element 'face' row 0: index 1e+20 is not a non-negative integer"),
            std::string::npos);
  EXPECT_NE(PlyError("h.ply", head + vertices + "end_header\n0 0 0\nnan 0 0\n0 1 0\n").find("h.ply: vertex 1 is not finite"),
            std::string::npos);
  // The control: the same file with good values reads.
  EXPECT_EQ(PlyError("i.ply", head + vertices + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                                 "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
            "no error");
}

}  // namespace
}  // namespace confmap
