#include "confmap/map/layer.h"

#include <gtest/gtest.h>

#include "confmap/map/voxels.h"

namespace confmap {
namespace {

TEST(Layer, AllocatesOnceAndFindsVoxelsAcrossBlocks) {
  Layer<TsdfVoxel> layer(GridGeometry(0.1f, 8));
  EXPECT_EQ(layer.Find({0, 0, 0}), nullptr);
  auto& a = layer.Allocate({-1, 0, 2});
  EXPECT_EQ(&layer.Allocate({-1, 0, 2}), &a);
  EXPECT_EQ(layer.size(), 1u);
  a.voxel(layer.geometry().LinearIndex({7, 0, 0})).distance = 0.5f;
  const TsdfVoxel* v = layer.FindVoxel(GlobalVoxelIndex{-1, 0, 16});
  ASSERT_NE(v, nullptr);
  EXPECT_FLOAT_EQ(v->distance, 0.5f);
  EXPECT_EQ(layer.FindVoxel(GlobalVoxelIndex{0, 0, 16}), nullptr);
  EXPECT_EQ(Layer<TsdfVoxel>::BytesPerVoxel(), 20u);
}

TEST(Layer, SortedIndicesAreOrdered) {
  Layer<TsdfVoxel> layer(GridGeometry(0.1f, 8));
  layer.Allocate({3, 0, 0});
  layer.Allocate({-2, 5, 1});
  layer.Allocate({-2, 4, 9});
  const auto idx = layer.SortedIndices();
  ASSERT_EQ(idx.size(), 3u);
  EXPECT_EQ(idx[0], (BlockIndex{-2, 4, 9}));
  EXPECT_EQ(idx[2], (BlockIndex{3, 0, 0}));
}

TEST(Layer, EachConsumerTakesOnlyItsOwnChanges) {
  Layer<TsdfVoxel> layer(GridGeometry(0.1f, 8));
  layer.Allocate({0, 0, 0}).MarkChanged();
  layer.Allocate({2, 0, 0});  // allocated but never written: not a change
  layer.Allocate({1, 0, 0}).MarkChanged();
  EXPECT_EQ(layer.TakeChanged(ChangeConsumer::kEsdf), (std::vector<BlockIndex>{{0, 0, 0}, {1, 0, 0}}));
  EXPECT_TRUE(layer.TakeChanged(ChangeConsumer::kEsdf).empty());
  // The mesher has not looked yet: it still sees both, and a block changed again since.
  layer.Find({0, 0, 0})->MarkChanged();
  EXPECT_EQ(layer.TakeChanged(ChangeConsumer::kMesh), (std::vector<BlockIndex>{{0, 0, 0}, {1, 0, 0}}));
  EXPECT_EQ(layer.TakeChanged(ChangeConsumer::kEsdf), (std::vector<BlockIndex>{{0, 0, 0}}));
}

}  // namespace
}  // namespace confmap
