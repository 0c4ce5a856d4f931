#include "confmap/io/map_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "confmap/core/error.h"
#include "tests/support/cli.h"
#include "tests/support/map_file_bytes.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string LoadError(const std::string& path) {
  try {
    LoadMap(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(loaded)";
}

bool SameTsdf(const TsdfLayer& a, const TsdfLayer& b) {
  if (a.SortedIndices() != b.SortedIndices()) return false;
  for (const BlockIndex& index : a.SortedIndices())
    for (int i = 0; i < a.geometry().voxels_per_block(); ++i) {
      const TsdfVoxel &x = a.Find(index)->voxel(i), &y = b.Find(index)->voxel(i);
      if (std::memcmp(&x.distance, &y.distance, 4) || std::memcmp(&x.weight, &y.weight, 4) ||
          std::memcmp(&x.confidence, &y.confidence, 4) || std::memcmp(&x.distance_variance, &y.distance_variance, 4) ||
          x.observations != y.observations || x.intensity != y.intensity || x.free_space != y.free_space)
        return false;
    }
  return true;
}

TEST(MapFile, RoundTripKeepsEveryVoxelTheEsdfAndTheOptions) {
  TsdfOptions o = testing::AnalyticTsdfOptions(0.05f, IntegratorKind::kProjective, DistanceModel::kPlane);
  o.weighting = Weighting::kConfidence;
  o.weight_update = WeightUpdate::kDecoupled;
  o.allocate_free_space = true;
  TsdfLayer tsdf(GridGeometry(o.voxel_size, o.voxels_per_side));
  const auto integrator = MakeTsdfIntegrator(o);
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), 0.6);
  cv::RNG rng(3);
  for (const Transform& pose : testing::SpherePoses()) {
    DepthFrame frame = testing::RenderFrame(scene, testing::SmallCamera(), pose);
    frame.confidence = cv::Mat(frame.depth.size(), CV_32F);
    rng.fill(frame.confidence, cv::RNG::UNIFORM, 0.2, 1.0);
    integrator->Integrate(frame, tsdf);
  }
  EsdfOptions eo;
  eo.max_distance = 1.0f;
  EsdfLayer esdf(tsdf.geometry());
  EsdfIntegrator(eo).UpdateAll(tsdf, esdf);

  const std::string dir = testing::FreshTempDir("map_file");
  MapFileInfo info;
  info.tsdf = o;
  info.esdf = eo;
  info.frames = 14;
  info.last_time = 1403715273.262143;
  info.origin = {512345.6, 5123456.7, -12.5};  // UTM-like, kept to the bit
  SaveMap(dir + "/a.cmap", tsdf, &esdf, info);
  SaveMap(dir + "/b.cmap", tsdf, &esdf, info);
  EXPECT_EQ(ReadBytes(dir + "/a.cmap"), ReadBytes(dir + "/b.cmap")) << "the same map writes the same bytes";
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().extension(), ".cmap") << "a temporary file was left: " << entry.path();

  const LoadedMap map = LoadMap(dir + "/a.cmap");
  EXPECT_TRUE(SameTsdf(map.tsdf, tsdf));
  std::size_t with_statistics = 0;
  for (const BlockIndex& index : map.tsdf.SortedIndices())
    for (const TsdfVoxel& v : *map.tsdf.Find(index))
      with_statistics += v.weight > 0 && !v.free_space && v.observations > 0 && v.distance_variance >= 0;
  EXPECT_GT(with_statistics, 1000u);  // the statistics are there to keep
  EXPECT_EQ(map.info.tsdf.weighting, Weighting::kConfidence);
  EXPECT_EQ(map.info.tsdf.weight_update, WeightUpdate::kDecoupled);
  EXPECT_FLOAT_EQ(map.info.tsdf.truncation, o.truncation);
  EXPECT_EQ(map.info.frames, 14);
  EXPECT_DOUBLE_EQ(map.info.last_time, 1403715273.262143);
  EXPECT_EQ(map.info.origin, info.origin);
  ASSERT_TRUE(map.esdf.has_value());
  ASSERT_EQ(map.esdf->SortedIndices(), esdf.SortedIndices());
  for (const BlockIndex& index : esdf.SortedIndices())
    for (int i = 0; i < esdf.geometry().voxels_per_block(); ++i) {
      const EsdfVoxel &x = map.esdf->Find(index)->voxel(i), &y = esdf.Find(index)->voxel(i);
      ASSERT_TRUE(x.distance == y.distance && x.flags == y.flags && x.site[0] == y.site[0] && x.site[2] == y.site[2]);
    }
  // The loaded TSDF's block summaries are rebuilt and its blocks are new to a mesher, not to the
  // ESDF that came with it.
  std::size_t inside = 0;
  for (const BlockIndex& index : map.tsdf.SortedIndices()) {
    inside += map.tsdf.Find(index)->summary.holds_inside;
    EXPECT_TRUE(map.tsdf.Find(index)->ChangedFor(ChangeConsumer::kMesh));
    EXPECT_FALSE(map.tsdf.Find(index)->ChangedFor(ChangeConsumer::kEsdf));
  }
  EXPECT_GT(inside, 10u);
  SaveMap(dir + "/no_esdf.cmap", tsdf, nullptr, info);
  EXPECT_FALSE(LoadMap(dir + "/no_esdf.cmap").esdf.has_value());
}

// A small map with arbitrary voxels, so that every byte and every length can be tried.
std::string SmallMapFile(const std::string& dir) {
  TsdfOptions o;
  o.voxel_size = 0.1f;
  o.voxels_per_side = 2;
  o.truncation = 0.3f;
  TsdfLayer tsdf(GridGeometry(o.voxel_size, o.voxels_per_side));
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (const BlockIndex& index : {BlockIndex{0, 0, 0}, BlockIndex{-3, 1, 7}, BlockIndex{2, -5, 0}}) {
    auto& block = tsdf.Allocate(index);
    for (TsdfVoxel& v : block) {
      v.distance = u(rng);
      v.weight = 1.0f + u(rng);
      v.confidence = 0.5f + u(rng);
      v.distance_variance = 0.01f * (0.3f + u(rng));
      v.observations = static_cast<uint16_t>(rng() & 255);
      v.intensity = static_cast<uint8_t>(rng() & 255);
    }
  }
  MapFileInfo info;
  info.tsdf = o;
  SaveMap(dir + "/small.cmap", tsdf, nullptr, info);
  return dir + "/small.cmap";
}

TEST(MapFile, EveryCorruptByteAndEveryTruncationGetsOneLineNamingTheFile) {
  const std::string dir = testing::FreshTempDir("map_corrupt");
  const std::string good = ReadBytes(SmallMapFile(dir));
  ASSERT_GT(good.size(), 500u);
  const std::string bad = dir + "/bad.cmap";
  auto expect_one_line = [&](const std::string& what) {
    const std::string e = LoadError(bad);
    ASSERT_EQ(e.rfind(bad + ": ", 0), 0u) << what << ": " << e;
    ASSERT_EQ(e.find('\n'), std::string::npos) << what << ": " << e;
  };
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::string bytes = good;
    bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
    WriteBytes(bad, bytes);
    expect_one_line("byte " + std::to_string(i) + " flipped");
  }
  for (std::size_t n = 0; n < good.size(); ++n) {
    WriteBytes(bad, good.substr(0, n));
    expect_one_line("cut to " + std::to_string(n) + " bytes");
  }
  WriteBytes(bad, good + "x");
  expect_one_line("a byte appended");

  // A flipped voxel names its block.
  std::string bytes = good;
  bytes[bytes.size() - 60] ^= 1;
  WriteBytes(bad, bytes);
  EXPECT_NE(LoadError(bad).find("TSDF block ("), std::string::npos) << LoadError(bad);
  // A file from a later format version is refused by version, not as corrupt.
  bytes = good;
  const uint32_t version = kMapFormatVersion + 1;
  std::memcpy(&bytes[8], &version, 4);
  uint32_t meta_bytes;
  std::memcpy(&meta_bytes, &bytes[12], 4);
  const uint32_t crc = Crc32(bytes.data(), 16 + meta_bytes);
  std::memcpy(&bytes[16 + meta_bytes], &crc, 4);
  WriteBytes(bad, bytes);
  EXPECT_EQ(LoadError(bad), bad + ": map format version 3; this confmap reads versions 1 to 2");
  EXPECT_EQ(LoadError(dir + "/absent.cmap"), dir + "/absent.cmap: no such map file");
}

// Format 1 had no distance statistics: its voxels load with them unknown (variance NaN, 0
// observations), and keep them unknown through a save in format 2. Control: a map fused now has
// them, and they survive the round trip (RoundTripKeepsEveryVoxelTheEsdfAndTheOptions).
TEST(MapFile, AFormatOneFileLoadsWithItsDistanceStatisticsUnknown) {
  const std::string dir = testing::FreshTempDir("map_file_v1");
  const std::string v1 = dir + "/v1.cmap";
  WriteBytes(v1, testing::HandWrittenMapFile());
  const LoadedMap old = LoadMap(v1);
  EXPECT_EQ(old.format_version, 1u);
  std::size_t observed = 0;
  for (const BlockIndex& index : old.tsdf.SortedIndices())
    for (const TsdfVoxel& v : *old.tsdf.Find(index)) {
      observed += v.weight > 0;
      EXPECT_TRUE(std::isnan(v.distance_variance));
      EXPECT_EQ(v.observations, 0);
    }
  EXPECT_EQ(observed, 8u);
  SaveMap(dir + "/v2.cmap", old.tsdf, nullptr, old.info);
  EXPECT_EQ(ReadBytes(dir + "/v2.cmap").substr(8, 4), std::string("\x02\x00\x00\x00", 4));
  const LoadedMap again = LoadMap(dir + "/v2.cmap");
  EXPECT_EQ(again.format_version, kMapFormatVersion);
  EXPECT_TRUE(SameTsdf(again.tsdf, old.tsdf));
}

TEST(MapFile, AWriterNeverWritesABlockItsReaderRefuses) {
  // A block beyond ±2¹⁹ voxels of the origin would save and then never load again.
  const GridGeometry g(0.05f, 16);
  TsdfLayer tsdf(g);
  tsdf.Allocate({static_cast<int>(g.MaxBlockIndex()) - 1, 0, 0}).voxel(0).weight = 1;
  const std::string dir = testing::FreshTempDir("map_file_range");
  MapFileInfo info;
  info.tsdf.voxel_size = 0.05f;
  SaveMap(dir + "/edge.cmap", tsdf, nullptr, info);
  EXPECT_EQ(LoadMap(dir + "/edge.cmap").tsdf.size(), 1u);
  tsdf.Allocate({static_cast<int>(g.MaxBlockIndex()), 0, 0}).voxel(0).weight = 1;
  try {
    SaveMap(dir + "/beyond.cmap", tsdf, nullptr, info);
    ADD_FAILURE() << "wrote a block its reader refuses";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("beyond.cmap: TSDF block (32768, 0, 0) lies beyond the 26214 m"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/beyond.cmap"));
}

TEST(MapFile, Crc32IsTheStandardOne) {
  // The check value of CRC-32/ISO-HDLC (zlib, PNG, gzip) for "123456789".
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
}

}  // namespace
}  // namespace confmap
