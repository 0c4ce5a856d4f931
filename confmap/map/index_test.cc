#include "confmap/map/index.h"

#include <gtest/gtest.h>

namespace confmap {
namespace {

TEST(GridGeometry, FloorDivisionAtNegativeValues) {
  EXPECT_EQ(FloorDiv(-1, 16), -1);
  EXPECT_EQ(FloorDiv(-16, 16), -1);
  EXPECT_EQ(FloorDiv(-17, 16), -2);
  EXPECT_EQ(FloorDiv(15, 16), 0);
  EXPECT_EQ(FloorDiv(16, 16), 1);
}

TEST(GridGeometry, GlobalLocalRoundTripIncludingNegatives) {
  // 16 takes the shift-and-mask path, 12 the divisions: both must floor.
  for (int side : {16, 12}) {
    const GridGeometry g(0.05f, side);
    for (int64_t x = -40; x <= 40; ++x) {
      const GlobalVoxelIndex v{x, -x - 1, 3 * x};
      const BlockIndex b = g.BlockOf(v);
      const VoxelIndex l = g.LocalOf(v);
      EXPECT_EQ(b.x, FloorDiv(x, side));
      EXPECT_EQ(b.y, FloorDiv(-x - 1, side));
      EXPECT_GE(l.x, 0);
      EXPECT_LT(l.x, side);
      EXPECT_GE(l.y, 0);
      EXPECT_LT(l.z, side);
      EXPECT_EQ(g.GlobalOf(b, l), v);
      EXPECT_EQ(g.FromLinear(g.LinearIndex(l)), l);
    }
  }
}

TEST(GridGeometry, PointsAtBlockBordersBelongToTheUpperBlock) {
  const GridGeometry g(0.25f, 8);  // block size exactly 2 m, representable
  EXPECT_EQ(g.BlockOf(Eigen::Vector3f(2.0f, 0.0f, -2.0f)), (BlockIndex{1, 0, -1}));
  EXPECT_EQ(g.BlockOf(Eigen::Vector3f(-1e-4f, 1.999f, -2.0001f)), (BlockIndex{-1, 0, -2}));
  EXPECT_EQ(g.VoxelOf(Eigen::Vector3f(-0.25f, -0.2499f, 0.25f)), (GlobalVoxelIndex{-1, -1, 1}));
}

TEST(GridGeometry, VoxelCentreMapsBackToItsVoxelAndBlock) {
  const GridGeometry g(0.05f, 16);
  for (int64_t x : {-33, -17, -16, -1, 0, 1, 15, 16, 31}) {
    const GlobalVoxelIndex v{x, x + 5, -x};
    const Eigen::Vector3f c = g.VoxelCenter(v);
    EXPECT_EQ(g.VoxelOf(c), v);
    EXPECT_EQ(g.BlockOf(c), g.BlockOf(v));
  }
}

}  // namespace
}  // namespace confmap
