#include "confmap/viz/map_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/atomic_file.h"
#include "confmap/core/colormap.h"
#include "confmap/core/error.h"

namespace confmap {
namespace {

constexpr float kPi = 3.14159265f;

// A pinhole camera looking at the map: camera coordinates x right, y down, z forward.
struct ViewCamera {
  Eigen::Matrix3f R_cam_world;
  Eigen::Vector3f eye;
  float focal = 1, cx = 0, cy = 0;

  Eigen::Vector3f ToCamera(const Eigen::Vector3f& p) const { return R_cam_world * (p - eye); }
};

// Looking along `forward` with world z up the picture, from far enough that the bounding sphere
// fits a 40° field of view; the focal length and centre then frame what the camera sees.
ViewCamera PlaceCamera(const Mesh& mesh, MapView view, int width, int height) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const Eigen::Vector3f& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const Eigen::Vector3f centre = 0.5f * (lo + hi);
  const float radius = std::max(0.5f * (hi - lo).norm(), 1e-3f);
  const float down = (view == MapView::kTop ? 60.0f : 20.0f) * kPi / 180.0f;  // below the horizon
  const Eigen::Vector3f forward = (std::cos(down) * Eigen::Vector3f::UnitY() - std::sin(down) * Eigen::Vector3f::UnitZ());
  const Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f image_down = forward.cross(right);
  ViewCamera camera;
  camera.R_cam_world.row(0) = right;
  camera.R_cam_world.row(1) = image_down;
  camera.R_cam_world.row(2) = forward;
  camera.eye = centre - forward * (radius / std::sin(20.0f * kPi / 180.0f));
  Eigen::Vector2f a = Eigen::Vector2f::Constant(std::numeric_limits<float>::max()), b = -a;
  for (const Eigen::Vector3f& v : mesh.vertices) {
    const Eigen::Vector3f q = camera.ToCamera(v);
    const Eigen::Vector2f n(q.x() / q.z(), q.y() / q.z());
    a = a.cwiseMin(n), b = b.cwiseMax(n);
  }
  const Eigen::Vector2f extent = (b - a).cwiseMax(1e-6f);
  camera.focal = 0.9f * std::min(width / extent.x(), 0.88f * height / extent.y());
  camera.cx = 0.5f * width - camera.focal * 0.5f * (a.x() + b.x());
  camera.cy = 0.44f * height - camera.focal * 0.5f * (a.y() + b.y());
  return camera;
}

// A projected vertex: pixel position, inverse depth (interpolates linearly on screen) and colour.
struct ScreenVertex {
  Eigen::Vector2f p;
  float inv_z = 0;
  Eigen::Vector3f bgr;
};

struct Canvas {
  cv::Mat image;
  std::vector<float> inv_depth;  // larger is nearer; 0 is empty

  float& At(int x, int y) { return inv_depth[static_cast<std::size_t>(y) * image.cols + x]; }
};

void FillTriangle(Canvas& canvas, const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c, float shade) {
  const float area = (b.p - a.p).x() * (c.p - a.p).y() - (b.p - a.p).y() * (c.p - a.p).x();
  if (std::abs(area) < 1e-9f) return;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.p.x(), b.p.x(), c.p.x()}))));
  const int x1 = std::min(canvas.image.cols - 1, static_cast<int>(std::ceil(std::max({a.p.x(), b.p.x(), c.p.x()}))));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.p.y(), b.p.y(), c.p.y()}))));
  const int y1 = std::min(canvas.image.rows - 1, static_cast<int>(std::ceil(std::max({a.p.y(), b.p.y(), c.p.y()}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector2f p(x + 0.5f, y + 0.5f);
      const float w0 = ((b.p - p).x() * (c.p - p).y() - (b.p - p).y() * (c.p - p).x()) / area;
      const float w1 = ((c.p - p).x() * (a.p - p).y() - (c.p - p).y() * (a.p - p).x()) / area;
      const float w2 = 1.0f - w0 - w1;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      const float inv_z = w0 * a.inv_z + w1 * b.inv_z + w2 * c.inv_z;
      float& nearest = canvas.At(x, y);
      if (inv_z <= nearest) continue;
      nearest = inv_z;
      const Eigen::Vector3f bgr = shade * (w0 * a.bgr + w1 * b.bgr + w2 * c.bgr);
      canvas.image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(bgr[0]), cv::saturate_cast<uint8_t>(bgr[1]),
                                                    cv::saturate_cast<uint8_t>(bgr[2]));
    }
}

// The VIBGYOR bar at the bottom right with its ends labelled.
void DrawColourBar(cv::Mat& image, float lo, float hi) {
  const int w = image.cols / 3, h = std::max(8, image.rows / 40);
  const int x0 = image.cols - w - image.cols / 30, y0 = image.rows - 2 * h - image.rows / 30;
  for (int x = 0; x < w; ++x) {
    const Rgb rgb = Vibgyor(lo + (hi - lo) * x / std::max(w - 1, 1), lo, hi);
    cv::line(image, {x0 + x, y0}, {x0 + x, y0 + h}, cv::Scalar(rgb[2], rgb[1], rgb[0]));
  }
  cv::rectangle(image, {x0 - 1, y0 - 1}, {x0 + w, y0 + h + 1}, cv::Scalar(60, 60, 60));
  const double font = std::max(0.4, image.cols / 1600.0);
  const int thick = std::max(1, image.cols / 1000), below = y0 + h + static_cast<int>(22 * font);
  const cv::Scalar ink(40, 40, 40);
  cv::putText(image, fmt::format("{:.2f}", lo), {x0, below}, cv::FONT_HERSHEY_SIMPLEX, font, ink, thick, cv::LINE_AA);
  const std::string high = fmt::format("{:.2f}", hi);
  int base = 0;
  const cv::Size size = cv::getTextSize(high, cv::FONT_HERSHEY_SIMPLEX, font, thick, &base);
  cv::putText(image, high, {x0 + w - size.width, below}, cv::FONT_HERSHEY_SIMPLEX, font, ink, thick, cv::LINE_AA);
  cv::putText(image, "confidence", {x0, y0 - static_cast<int>(8 * font)}, cv::FONT_HERSHEY_SIMPLEX, font, ink, thick,
              cv::LINE_AA);
}

// The picture cut to the drawn pixels' rows with a margin (a long map seen from the side is a
// band), keeping room below for the colour bar; the width stays.
cv::Mat CropToDrawn(const cv::Mat& image, bool bar) {
  cv::Mat white;
  cv::inRange(image, cv::Scalar(255, 255, 255), cv::Scalar(255, 255, 255), white);
  const cv::Mat drawn = 255 - white;
  const cv::Rect box = cv::boundingRect(drawn);
  if (box.area() == 0) return image.clone();
  const int margin = image.cols / 25, bar_room = bar ? image.rows / 12 + image.cols / 40 : 0;
  const int top = std::max(0, box.y - margin);
  const int bottom = std::min(image.rows, box.y + box.height + margin + bar_room);
  const int height = std::max(bottom - top, image.cols / 4);
  cv::Mat out(height, image.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  image.rowRange(top, bottom).copyTo(out.rowRange(0, bottom - top));
  return out;
}

}  // namespace

cv::Mat RenderMapView(const Mesh& mesh, MapView view, const MapRenderOptions& options) {
  const int width = options.width, height = options.width * 3 / 4;
  Canvas canvas{cv::Mat(height, width, CV_8UC3, cv::Scalar(255, 255, 255)),
                std::vector<float>(static_cast<std::size_t>(width) * height, 0.0f)};
  if (!mesh.vertices.empty()) {
    const ViewCamera camera = PlaceCamera(mesh, view, width, height);
    std::vector<ScreenVertex> screen(mesh.vertices.size());
    std::vector<Eigen::Vector3f> in_camera(mesh.vertices.size());
    for (std::size_t i = 0; i < screen.size(); ++i) {
      const Eigen::Vector3f q = in_camera[i] = camera.ToCamera(mesh.vertices[i]);
      screen[i].p = Eigen::Vector2f(camera.cx + camera.focal * q.x() / q.z(), camera.cy + camera.focal * q.y() / q.z());
      screen[i].inv_z = 1.0f / q.z();
      const Rgb rgb = mesh.confidence.empty() ? Rgb{200, 200, 200}
                                              : Vibgyor(mesh.confidence[i], options.confidence_min, options.confidence_max);
      screen[i].bgr = Eigen::Vector3f(rgb[2], rgb[1], rgb[0]);
    }
    // A head light a little above and to the left of the camera; shading spans half the range so
    // a face at a grazing angle keeps a colour that still reads on the scale.
    const Eigen::Vector3f light = Eigen::Vector3f(-0.2f, -0.3f, -1.0f).normalized();
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3f &a = in_camera[t[0]], &b = in_camera[t[1]], &c = in_camera[t[2]];
      if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
      const Eigen::Vector3f n = (b - a).cross(c - a);
      if (n.dot(a) >= 0) continue;  // facing away from the camera
      const float shade = 0.5f + 0.5f * std::abs(n.normalized().dot(light));
      FillTriangle(canvas, screen[t[0]], screen[t[1]], screen[t[2]], shade);
    }
  }
  cv::Mat framed = CropToDrawn(canvas.image, options.colour_bar);
  if (options.colour_bar) DrawColourBar(framed, options.confidence_min, options.confidence_max);
  return framed;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) Fail("{}: cannot encode PNG", path);
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size()); });
}

}  // namespace confmap
