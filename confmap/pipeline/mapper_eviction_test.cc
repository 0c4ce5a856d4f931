// Eviction: a map kept under a memory cap by spilling blocks far from the camera ends equal to the
// map built without the cap, and the cap really bites (blocks leave and come back).
#include <filesystem>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/pipeline/mapper.h"
#include "tests/support/cli.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

// A 24 m corridor walked to its far end and back: the start leaves the radius on the way out
// and returns on the way back.
struct Corridor {
  sim::Scene scene = testing::RoomScene({-1, -1.5, 0}, {23, 1.5, 2.5}, {11, 0.6, 0.8}, 0.4);
  std::vector<Transform> poses;
  Corridor() {
    for (int i = 0; i <= 80; ++i) {
      const double s = i <= 40 ? i / 40.0 : (80 - i) / 40.0;  // out and back
      const double x = 20.0 * s, yaw = 0.6 * std::sin(0.5 * i);
      const Eigen::Vector3d eye(x, 0.0, 1.2);
      poses.push_back(testing::LookAt(eye, eye + Eigen::Vector3d(std::cos(yaw), std::sin(yaw), -0.25)));
    }
  }
};

MapperOptions CorridorOptions() {
  MapperOptions o;
  o.tsdf = testing::AnalyticTsdfOptions(0.05f, IntegratorKind::kProjective, DistanceModel::kRay);
  o.tsdf.max_depth = 2.5f;
  o.tsdf.threads = 1;
  return o;
}

TEST(MapperEviction, MapUnderACapEqualsTheUncappedMapAndBlocksLeaveAndReturn) {
  const Corridor corridor;
  const PinholeCamera camera = testing::SmallCamera();
  Mapper reference(CorridorOptions(), camera);
  MapperOptions capped_options = CorridorOptions();
  capped_options.max_memory_mb = 2.0;
  Mapper capped(capped_options, camera);
  const std::string spill = testing::FreshTempDir("mapper_eviction") + "/map.spill";
  capped.EnableEviction(spill);
  std::size_t evicted = 0, restored = 0;
  for (const Transform& T : corridor.poses) {
    const DepthFrame frame = testing::RenderFrame(corridor.scene, camera, T);
    reference.IntegrateDepth(frame, T);
    const MapperFrameStats s = capped.IntegrateDepth(frame, T);
    evicted += s.blocks_evicted;
    restored += s.blocks_restored;
  }
  // The cause happened: the uncapped map outgrew the cap, blocks left and some came back.
  ASSERT_GT(reference.resident_mb(), 2 * capped_options.max_memory_mb);
  EXPECT_GT(evicted, 100u);
  EXPECT_GT(restored, 20u);
  EXPECT_GT(capped.spilled_blocks(), 0u);
  EXPECT_TRUE(std::filesystem::exists(spill));
  // Between frames the map in memory stays near the cap: one frame's new blocks over it at most.
  EXPECT_LT(capped.peak_resident_mb(), 0.6 * reference.peak_resident_mb());

  // Whole-map reads see every block: the same voxels, bit for bit, as without eviction.
  const Mesh a = reference.ExtractMesh(), b = capped.ExtractMesh();
  EXPECT_EQ(capped.spilled_blocks(), 0u);
  ASSERT_EQ(capped.tsdf().size(), reference.tsdf().size());
  for (const BlockIndex& index : reference.tsdf().SortedIndices()) {
    const TsdfBlock* x = reference.tsdf().Find(index);
    const TsdfBlock* y = capped.tsdf().Find(index);
    ASSERT_NE(y, nullptr);
    for (int i = 0; i < 512; ++i) {
      ASSERT_EQ(x->voxel(i).distance, y->voxel(i).distance);
      ASSERT_EQ(x->voxel(i).weight, y->voxel(i).weight);
      ASSERT_EQ(x->voxel(i).confidence, y->voxel(i).confidence);
    }
  }
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_GT(a.vertices.size(), 1000u);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]);
}

TEST(MapperEviction, NeedsACapAndTheEsdfOffAndRemovesItsSpillFile) {
  const PinholeCamera camera = testing::SmallCamera();
  const std::string dir = testing::FreshTempDir("mapper_eviction_bad");
  EXPECT_THROW(Mapper(CorridorOptions(), camera).EnableEviction(dir + "/a"), Error);
  MapperOptions esdf = CorridorOptions();
  esdf.max_memory_mb = 1;
  esdf.esdf.enabled = true;
  EXPECT_THROW(Mapper(esdf, camera).EnableEviction(dir + "/b"), Error);
  {
    MapperOptions o = CorridorOptions();
    o.max_memory_mb = 0.01;
    Mapper mapper(o, camera);
    mapper.EnableEviction(dir + "/c");
    const Corridor corridor;
    for (int i = 0; i <= 40; i += 8)
      mapper.IntegrateDepth(testing::RenderFrame(corridor.scene, camera, corridor.poses[i]), corridor.poses[i]);
    EXPECT_GT(mapper.spilled_blocks(), 0u);
    EXPECT_TRUE(std::filesystem::exists(dir + "/c"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/c"));  // the Mapper took its scratch file with it
}

}  // namespace
}  // namespace confmap
