// The memory estimate against the blocks a map really allocates: a closed room seen from inside,
// with and without free space, at two voxel sizes.
#include "confmap/pipeline/map_memory.h"

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/pipeline/mapper.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

struct Measured {
  MapMemoryEstimate estimate;
  std::size_t blocks = 0;
};

// Maps the room [-3, 3] × [-2, 2] × [0, 3] from 12 views turning about its centre.
Measured MapRoom(float voxel, bool esdf) {
  const sim::Scene room = testing::RoomScene({-3, -2, 0}, {3, 2, 3}, {1.5, 0.5, 1.0}, 0.4);
  const PinholeCamera camera = testing::SmallCamera();
  MapperOptions options;
  options.tsdf.voxel_size = voxel;
  options.tsdf.threads = 1;
  options.esdf.enabled = esdf;
  Mapper mapper(options, camera);
  std::vector<Transform> path;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12;
    const Eigen::Vector3d eye(0.3 * std::cos(a), 0.3 * std::sin(a), 1.5);
    path.push_back(testing::LookAt(eye, eye + Eigen::Vector3d(std::cos(a), std::sin(a), -0.3)));
    mapper.IntegrateDepth(testing::RenderFrame(room, camera, path.back()), path.back());
  }
  const TsdfOptions& tsdf = mapper.options().tsdf;
  return {EstimateMapMemory(tsdf, tsdf.allocate_free_space, esdf, camera, path), mapper.tsdf().size()};
}

// The estimate is an upper bound that is not wildly above what the map takes: a cap it gives
// refuses a run only when the map could come near it. Free space is the looser one: the room is
// 3 m tall, while the estimate can only grow the path by max_depth (6 m) on every side.
TEST(MapMemory, EstimateBoundsTheBlocksARoomAllocatesWithinAFewTimes) {
  for (const float voxel : {0.05f, 0.025f}) {
    for (const bool esdf : {false, true}) {
      const Measured m = MapRoom(voxel, esdf);
      SCOPED_TRACE(::testing::Message() << "voxel " << voxel << " esdf " << esdf << ": estimate " << m.estimate.blocks
                                      << " blocks, allocated " << m.blocks);
      ASSERT_GT(m.blocks, 0u);
      EXPECT_GE(m.estimate.blocks, m.blocks);
      EXPECT_LE(m.estimate.blocks, (esdf ? 20 : 8) * m.blocks);
    }
  }
}

TEST(MapMemory, RefusesAboveTheCapNamingTheOptionAndPassesBelowIt) {
  const Measured m = MapRoom(0.05f, false);
  TsdfOptions tsdf;
  EXPECT_NO_THROW(CheckMapMemory(m.estimate, tsdf, m.estimate.megabytes * 1.01, "--max-memory-mb"));
  try {
    CheckMapMemory(m.estimate, tsdf, m.estimate.megabytes * 0.99, "--max-memory-mb");
    FAIL() << "no error below the estimate";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("the cap of"), std::string::npos) << what;
    EXPECT_NE(what.find("(--max-memory-mb)"), std::string::npos) << what;
  }
  EXPECT_THROW(CheckMapMemory(m.estimate, tsdf, -1, "--max-memory-mb"), Error);
  // 0 means the memory available: a 2-mm map of a 12 m tank never fits.
  MapMemoryEstimate huge = m.estimate;
  huge.megabytes = 1e9;
  EXPECT_THROW(CheckMapMemory(huge, tsdf, 0, "--max-memory-mb"), Error);
  EXPECT_GT(AvailableMemoryMb(), 0);
}

}  // namespace
}  // namespace confmap
