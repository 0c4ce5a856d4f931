#include "confmap/viz/esdf_slice.h"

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

}  // namespace
}  // namespace confmap
