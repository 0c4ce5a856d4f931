#include "confmap/viz/map_render.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace confmap {
namespace {

// A 2 × 1 m floor at height z facing up (+z), all of one confidence.
Mesh Floor(float z, float confidence) {
  Mesh m;
  m.vertices = {{0, 0, z}, {2, 0, z}, {2, 1, z}, {0, 1, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};  // counter-clockwise seen from above
  m.confidence.assign(4, confidence);
  return m;
}

MapRenderOptions NoBar() {
  MapRenderOptions options;
  options.width = 400;
  options.colour_bar = false;
  return options;
}

bool White(const cv::Vec3b& p) { return p == cv::Vec3b(255, 255, 255); }

// The bounding box of the drawn (non-white) pixels.
cv::Rect Drawn(const cv::Mat& image) {
  cv::Mat white;
  cv::inRange(image, cv::Scalar(255, 255, 255), cv::Scalar(255, 255, 255), white);
  const cv::Mat drawn = 255 - white;
  return cv::boundingRect(drawn);
}

TEST(MapRender, TheTopViewFramesTheFloorInItsConfidenceColour) {
  const cv::Mat red = RenderMapView(Floor(0, 1.0f), MapView::kTop, NoBar());
  ASSERT_EQ(red.cols, 400);
  ASSERT_LE(red.rows, 300);
  const cv::Rect box = Drawn(red);
  EXPECT_GT(box.width, 0.6 * red.cols);  // framed: the floor fills most of the picture …
  EXPECT_GT(box.x, 0);                   // … and none of it is cut off
  EXPECT_LT(box.x + box.width, red.cols);
  EXPECT_GT(box.y, 0);
  EXPECT_LT(box.y + box.height, red.rows);
  const cv::Vec3b centre = red.at<cv::Vec3b>(box.y + box.height / 2, box.x + box.width / 2);
  EXPECT_GT(centre[2], 100);  // BGR: red, shaded
  EXPECT_EQ(centre[1], 0);
  EXPECT_EQ(centre[0], 0);
  // The same floor at the lowest confidence is violet: red and blue, no green.
  const cv::Vec3b violet = RenderMapView(Floor(0, 0.0f), MapView::kTop, NoBar()).at<cv::Vec3b>(
      box.y + box.height / 2, box.x + box.width / 2);
  EXPECT_GT(violet[0], 100);
  EXPECT_GT(violet[2], 60);
  EXPECT_EQ(violet[1], 0);
}

TEST(MapRender, TheNearerSurfaceHidesTheFartherAndBackFacesAreCulled) {
  Mesh two = Floor(0, 0.0f);  // violet below …
  const Mesh upper = Floor(0.3f, 1.0f);  // … red above
  for (const auto& v : upper.vertices) two.vertices.push_back(v), two.confidence.push_back(1.0f);
  for (const auto& t : upper.triangles) two.triangles.push_back(t + Eigen::Vector3i::Constant(4));
  const cv::Mat top = RenderMapView(two, MapView::kTop, NoBar());
  const cv::Rect box = Drawn(top);
  const cv::Vec3b centre = top.at<cv::Vec3b>(box.y + box.height / 2, box.x + box.width / 2);
  EXPECT_EQ(centre[0], 0) << "the upper, red floor is in front";
  // Turned to face down, away from a top view, the upper floor is culled: the violet one shows.
  for (std::size_t t = 2; t < two.triangles.size(); ++t) std::swap(two.triangles[t][1], two.triangles[t][2]);
  const cv::Mat culled = RenderMapView(two, MapView::kTop, NoBar());
  const cv::Rect box2 = Drawn(culled);
  EXPECT_GT(culled.at<cv::Vec3b>(box2.y + box2.height / 2, box2.x + box2.width / 2)[0], 100);
  // Control: one floor facing down alone leaves the picture white.
  Mesh ceiling = Floor(0, 1.0f);
  for (auto& t : ceiling.triangles) std::swap(t[1], t[2]);
  const cv::Mat empty = RenderMapView(ceiling, MapView::kTop, NoBar());
  EXPECT_EQ(Drawn(empty).area(), 0);
}

TEST(MapRender, TheSideViewSeesAWallFacingItAndTheBarShowsTheScale) {
  Mesh wall;  // the plane y = 1 facing −y, towards a camera looking along +y
  wall.vertices = {{0, 1, 0}, {2, 1, 0}, {2, 1, 1}, {0, 1, 1}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  wall.confidence.assign(4, 0.5f);
  const cv::Mat side = RenderMapView(wall, MapView::kSide, NoBar());
  const cv::Rect box = Drawn(side);
  EXPECT_GT(box.area(), 0.2 * side.total());
  const cv::Vec3b green = side.at<cv::Vec3b>(box.y + box.height / 2, box.x + box.width / 2);
  EXPECT_GT(green[1], 100);  // 0.5 is the scale's green
  EXPECT_LT(green[2], 60);
  // Grey without confidence; the bar at the bottom right runs from violet to red.
  wall.confidence.clear();
  MapRenderOptions with_bar = NoBar();
  with_bar.colour_bar = true;
  const cv::Mat grey = RenderMapView(wall, MapView::kSide, with_bar);
  const cv::Vec3b g = grey.at<cv::Vec3b>(box.y + box.height / 2, box.x + box.width / 2);
  EXPECT_EQ(g[0], g[1]);
  EXPECT_EQ(g[1], g[2]);
  bool violet = false, red = false;
  for (int x = grey.cols / 2; x < grey.cols; ++x)
    for (int y = grey.rows * 3 / 4; y < grey.rows; ++y) {
      const cv::Vec3b p = grey.at<cv::Vec3b>(y, x);
      violet |= p == cv::Vec3b(211, 0, 148);
      red |= p == cv::Vec3b(0, 0, 255);
    }
  EXPECT_TRUE(violet);
  EXPECT_TRUE(red);
  EXPECT_FALSE(White(grey.at<cv::Vec3b>(box.y + box.height / 2, box.x + box.width / 2)));
}

}  // namespace
}  // namespace confmap
