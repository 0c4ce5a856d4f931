#include "confmap/viz/esdf_slice.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/colormap.h"

namespace confmap {
namespace {

TEST(EsdfSlice, ColoursDistanceInsideAndUnknownWithYUp) {
  EsdfLayer esdf(GridGeometry(0.1f, 4));
  const GridGeometry& g = esdf.geometry();
  esdf.Allocate({0, 0, 0});
  esdf.Allocate({1, 0, 0});  // the picture spans both blocks: 8 × 4 voxels
  auto set = [&](float x, float y, float distance) {
    EsdfVoxel* v = esdf.FindVoxel(g.VoxelOf(Eigen::Vector3f(x, y, 0.15f)));
    v->flags = EsdfVoxel::kObserved | (distance < 0 ? EsdfVoxel::kInside : 0);
    v->distance = distance;
  };
  set(0.05f, 0.05f, 0.0f);   // bottom-left voxel: at a surface
  set(0.75f, 0.35f, 2.0f);   // top-right voxel: far
  set(0.35f, 0.05f, -0.1f);  // inside
  const cv::Mat image = RenderEsdfSlice(esdf, {0.15f, 2.0f, 2});
  ASSERT_EQ(image.cols, 16);
  ASSERT_EQ(image.rows, 8);
  const Rgb violet = Vibgyor(0.0f, 0.0f, 2.0f), red = Vibgyor(2.0f, 0.0f, 2.0f);
  EXPECT_EQ(image.at<cv::Vec3b>(7, 0), cv::Vec3b(violet[2], violet[1], violet[0]));
  EXPECT_EQ(image.at<cv::Vec3b>(0, 15), cv::Vec3b(red[2], red[1], red[0]));
  EXPECT_EQ(image.at<cv::Vec3b>(7, 6), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(image.at<cv::Vec3b>(3, 8), cv::Vec3b(40, 40, 40));
  // A cut above the map: a small blank picture.
  EXPECT_EQ(RenderEsdfSlice(esdf, {5.0f, 2.0f, 2}).at<cv::Vec3b>(0, 0), cv::Vec3b(40, 40, 40));
}

TEST(EsdfSlice, TheSampledGridHoldsTheDistancesWhereTheVoxelsAre) {
  EsdfLayer esdf(GridGeometry(0.1f, 4));
  const GridGeometry& g = esdf.geometry();
  esdf.Allocate({-1, 2, 0});
  esdf.Allocate({0, 2, 0});
  EsdfVoxel* v = esdf.FindVoxel(g.VoxelOf(Eigen::Vector3f(-0.25f, 0.95f, 0.15f)));
  v->flags = EsdfVoxel::kObserved;
  v->distance = 0.7f;
  const EsdfSliceGrid grid = SampleEsdfSlice(esdf, 0.15f);
  EXPECT_EQ(grid.nx, 8);
  EXPECT_EQ(grid.ny, 4);
  EXPECT_FLOAT_EQ(grid.x0, -0.4f);
  EXPECT_FLOAT_EQ(grid.y0, 0.8f);
  EXPECT_FLOAT_EQ(grid.z, 0.15f);
  // (-0.25, 0.95) lies in cell (1, 1): x0 + 0.1 … x0 + 0.2, y0 + 0.1 … y0 + 0.2.
  EXPECT_FLOAT_EQ(grid.At(1, 1), 0.7f);
  int known = 0;
  for (float d : grid.values) known += !std::isnan(d);
  EXPECT_EQ(known, 1);
  EXPECT_TRUE(SampleEsdfSlice(esdf, 1.0f).empty());  // no block at that height
}

}  // namespace
}  // namespace confmap
