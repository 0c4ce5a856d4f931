#include "confmap/viz/view_page.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/viz/viewer_script.h"

namespace confmap {
namespace {

// The text between `open` (the element's start tag) and the next "</script>".
std::string Element(const std::string& html, const std::string& open) {
  const std::size_t start = html.find(open);
  if (start == std::string::npos) return "";
  const std::size_t body = start + open.size();
  return html.substr(body, html.find("</script>", body) - body);
}

std::string DecodeBase64(const std::string& text) {
  std::string out;
  uint32_t word = 0;
  int bits = 0;
  for (char c : text) {
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = std::strchr(alphabet, c);
    if (c == '=' || !at || c == '\0') continue;
    word = (word << 6) | static_cast<uint32_t>(at - alphabet);
    bits += 6;
    if (bits >= 8) bits -= 8, out += static_cast<char>((word >> bits) & 0xff);
  }
  return out;
}

// The page's meta JSON and one of its float arrays, read back the way the viewer reads them.
struct Page {
  nlohmann::json meta;
  std::string blob;

  explicit Page(const std::string& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    const std::string html = text.str();
    meta = nlohmann::json::parse(Element(html, "<script type=\"application/json\" id=\"confmap-meta\">"));
    blob = DecodeBase64(Element(html, "<script type=\"application/octet-stream\" id=\"confmap-data\">"));
  }
  template <class T>
  std::vector<T> Array(const std::string& name) const {
    const nlohmann::json& a = meta["arrays"][name];
    std::vector<T> out(a["length"].get<std::size_t>());
    const std::size_t offset = a["offset"].get<std::size_t>();
    EXPECT_EQ(offset % 4, 0u) << name;
    EXPECT_LE(offset + out.size() * sizeof(T), blob.size()) << name;
    std::memcpy(out.data(), blob.data() + offset, out.size() * sizeof(T));
    return out;
  }
};

// An n × n sheet of 0.1 m squares, two triangles each, vertex confidence rising along x.
Mesh Sheet(int n) {
  Mesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      mesh.vertices.emplace_back(0.1f * i, 0.1f * j, 0.0f);
      mesh.confidence.push_back(static_cast<float>(i) / n);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      mesh.triangles.emplace_back(a, b, d);
      mesh.triangles.emplace_back(a, d, c);
    }
  return mesh;
}

ViewData SheetView(int n) {
  ViewData view;
  view.title = "a </script> title";
  view.mesh = Sheet(n);
  view.voxel_size = 0.1f;
  view.voxels.points = view.mesh.vertices;
  view.voxels.properties = {{"confidence", view.mesh.confidence}, {"weight", {}}, {"observations", {}}};
  for (std::size_t i = 0; i < view.voxels.points.size(); ++i) {
    view.voxels.properties[1].values.push_back(10.0f + i);
    view.voxels.properties[2].values.push_back(static_cast<float>(i));
  }
  view.trajectory = {{0, 0, 1}, {1, 0, 1}};
  view.metrics = {{"note", "</script><b>"}, {"frames", 2}};
  return view;
}

TEST(ViewPage, ArraysAreSortedByConfidenceAndMatchTheMap) {
  if (!ViewerAvailable()) GTEST_SKIP() << kNoViewerReason;
  const std::string path = testing::TempDir() + "/view_page_sorted.html";
  const ViewData view = SheetView(4);
  WriteViewPage(path, view);
  const Page page(path);  // parses: the "</script>" in the title and metrics did not end an element early
  EXPECT_EQ(page.meta["metrics"]["note"], "</script><b>");
  EXPECT_EQ(page.meta["mesh"]["triangles"], 32);
  EXPECT_FALSE(page.meta["mesh"]["decimated"].get<bool>());
  const auto triangle_confidence = page.Array<float>("triangle_confidence");
  const auto indices = page.Array<uint32_t>("mesh_indices");
  const auto confidence = page.Array<float>("mesh_confidence");
  ASSERT_EQ(indices.size(), 3 * triangle_confidence.size());
  for (std::size_t t = 0; t < triangle_confidence.size(); ++t) {
    if (t > 0) {
      EXPECT_GE(triangle_confidence[t - 1], triangle_confidence[t]);
    }
    const float mean = (confidence[indices[3 * t]] + confidence[indices[3 * t + 1]] + confidence[indices[3 * t + 2]]) / 3;
    EXPECT_NEAR(triangle_confidence[t], mean, 1e-6f);
  }
  // Each voxel keeps its own values through the sort: weight and observations were 10 + i and i.
  const auto voxel_confidence = page.Array<float>("voxel_confidence");
  const auto weight = page.Array<float>("voxel_weight");
  const auto observations = page.Array<float>("voxel_observations");
  const auto positions = page.Array<float>("voxel_positions");
  ASSERT_EQ(voxel_confidence.size(), view.voxels.points.size());
  for (std::size_t k = 0; k < voxel_confidence.size(); ++k) {
    if (k > 0) {
      EXPECT_GE(voxel_confidence[k - 1], voxel_confidence[k]);
    }
    const auto i = static_cast<std::size_t>(observations[k]);
    EXPECT_EQ(weight[k], 10.0f + i);
    EXPECT_EQ(positions[3 * k], view.voxels.points[i].x());
    EXPECT_EQ(voxel_confidence[k], view.mesh.confidence[i]);
  }
  EXPECT_TRUE(std::isnan(page.Array<float>("voxel_distance_std")[0]));  // absent from the cloud: unknown
  EXPECT_EQ(page.Array<float>("trajectory").size(), 6u);
  EXPECT_TRUE(page.meta["esdf_slice"].is_null());
}

TEST(ViewPage, ALargeMeshIsDecimatedToTheBudgetAndSaysSo) {
  if (!ViewerAvailable()) GTEST_SKIP() << kNoViewerReason;
  const std::string path = testing::TempDir() + "/view_page_decimated.html";
  ViewPageOptions options;
  options.max_triangles = 50;
  options.max_voxels = 30;
  WriteViewPage(path, SheetView(20), options);  // 800 triangles
  const Page page(path);
  EXPECT_TRUE(page.meta["mesh"]["decimated"].get<bool>());
  EXPECT_EQ(page.meta["mesh"]["triangles_total"], 800);
  EXPECT_LE(page.meta["mesh"]["triangles"].get<int>(), 50);
  EXPECT_GT(page.meta["mesh"]["triangles"].get<int>(), 0);
  EXPECT_EQ(page.meta["voxels"]["count"], 30);
  EXPECT_EQ(page.meta["voxels"]["count_total"], 441);
}

TEST(ClusterVertices, MergesVerticesPerCellAndKeepsTheExtent) {
  const Mesh sheet = Sheet(40);  // 4 m × 4 m
  const Mesh coarse = ClusterVertices(sheet, 0.4f);
  EXPECT_LT(coarse.triangles.size(), sheet.triangles.size() / 4);
  EXPECT_GT(coarse.triangles.size(), 50u);
  float lo = 1e9f, hi = -1e9f;
  for (const auto& v : coarse.vertices) lo = std::min(lo, v.x()), hi = std::max(hi, v.x());
  EXPECT_LT(lo, 0.3f);
  EXPECT_GT(hi, 3.7f);
  // Confidence is the cell's mean: it still rises along x as the merged positions do.
  ASSERT_EQ(coarse.confidence.size(), coarse.vertices.size());
  for (std::size_t v = 0; v < coarse.vertices.size(); ++v) EXPECT_NEAR(coarse.confidence[v], coarse.vertices[v].x() / 4.0f, 1e-4f);
  // A cell finer than the vertex spacing changes nothing.
  EXPECT_EQ(ClusterVertices(sheet, 0.01f).triangles.size(), sheet.triangles.size());
}

TEST(ViewPage, ABuildWithoutTheViewerRefusesNamingTheFile) {
  if (ViewerAvailable()) GTEST_SKIP() << "this build has the viewer";
  try {
    WriteViewPage("/tmp/never.html", SheetView(2));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/never.html: not written"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists("/tmp/never.html"));
}

}  // namespace
}  // namespace confmap
