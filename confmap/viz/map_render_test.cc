#include "confmap/viz/map_render.h"

#include <gtest/gtest.h>

namespace confmap {
namespace {

// A floor square facing up (+z), and a red voxel on it.
Mesh Floor() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};  // counter-clockwise seen from above
  return m;
}

TEST(MapRender, TopViewShowsAnUpFacingFloorAndItsVoxels) {
  PointCloud voxels;
  voxels.points = {{1.0f, 0.5f, 0.0f}};
  voxels.colors = {Rgb{255, 0, 0}};
  MapRenderOptions options;
  options.width = 200;
  options.voxel_size = 0.1f;
  const cv::Mat top = RenderMapView(Floor(), voxels, MapView::kTop, options);
  ASSERT_EQ(top.cols, 200);
  EXPECT_NEAR(top.rows, 200 * 0.5 * (1 + 2 * 0.1 / 1.0) / (1 + 0.1), 20);  // aspect of the 2×1 m floor
  const cv::Vec3b centre = top.at<cv::Vec3b>(top.rows / 2, top.cols / 2);
  EXPECT_EQ(centre, cv::Vec3b(0, 0, 255));  // BGR red voxel on top
  const cv::Vec3b floor = top.at<cv::Vec3b>(top.rows / 2, top.cols / 4);
  EXPECT_EQ(floor[0], floor[2]);  // grey
  EXPECT_LT(floor[0], 255);       // drawn, not background
}

TEST(MapRender, BackFacesAreCulled) {
  Mesh ceiling = Floor();
  for (auto& t : ceiling.triangles) std::swap(t[1], t[2]);  // now facing down, away from a top view
  MapRenderOptions options;
  options.width = 100;
  options.draw_voxels = false;
  const cv::Mat top = RenderMapView(ceiling, PointCloud{}, MapView::kTop, options);
  EXPECT_EQ(top.at<cv::Vec3b>(top.rows / 2, top.cols / 2), cv::Vec3b(255, 255, 255));
}

}  // namespace
}  // namespace confmap
