#include "confmap/viz/map_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {
namespace {

// Screen coordinates (x right, y down, depth growing away from the viewer) of a world point.
Eigen::Vector3f ToView(const Eigen::Vector3f& p, MapView view) {
  return view == MapView::kTop ? Eigen::Vector3f(p.x(), -p.y(), -p.z()) : Eigen::Vector3f(p.x(), -p.z(), p.y());
}

// The picture and its depth buffer, with the orthographic mapping from view coordinates to pixels.
struct Canvas {
  cv::Mat image;
  std::vector<float> zbuffer;
  Eigen::Vector3f lo;
  float scale = 1;  // pixels per metre

  Eigen::Vector2f Pixel(const Eigen::Vector3f& q) const {
    return Eigen::Vector2f((q.x() - lo.x()) * scale, (q.y() - lo.y()) * scale);
  }
  float& Depth(int x, int y) { return zbuffer[static_cast<std::size_t>(y) * image.cols + x]; }
};

// A white canvas that frames every view point with a small margin, `width` pixels wide.
Canvas FramedCanvas(const std::vector<Eigen::Vector3f>& points, const MapRenderOptions& options) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const Eigen::Vector3f& q : points) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const float margin = 0.02f * std::max(hi.x() - lo.x(), hi.y() - lo.y()) + options.voxel_size;
  lo.head<2>().array() -= margin;
  hi.head<2>().array() += margin;
  Canvas canvas;
  canvas.lo = lo;
  canvas.scale = options.width / std::max(hi.x() - lo.x(), 1e-3f);
  const int height = std::clamp(static_cast<int>(std::ceil((hi.y() - lo.y()) * canvas.scale)), 16, 8 * options.width);
  canvas.image = cv::Mat(height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  canvas.zbuffer.assign(static_cast<std::size_t>(height) * options.width, std::numeric_limits<float>::infinity());
  return canvas;
}

// One triangle of view points, flat-shaded by its angle to the light, behind the depth buffer.
void DrawTriangle(Canvas& canvas, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                  const Eigen::Vector3f& light) {
  // ToView is a rotation, so winding is kept; the viewer looks along +depth.
  const Eigen::Vector3f n = (b - a).cross(c - a);
  if (n.z() >= 0) return;  // facing away
  const auto grey = static_cast<uint8_t>(70.0f + 170.0f * std::abs(n.normalized().dot(light)));
  const Eigen::Vector2f pa = canvas.Pixel(a), pb = canvas.Pixel(b), pc = canvas.Pixel(c);
  const float area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
  if (std::abs(area) < 1e-12f) return;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
  const int x1 = std::min(canvas.image.cols - 1, static_cast<int>(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
  const int y1 = std::min(canvas.image.rows - 1, static_cast<int>(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector2f p(x + 0.5f, y + 0.5f);
      const float w0 = ((pb - p).x() * (pc - p).y() - (pb - p).y() * (pc - p).x()) / area;
      const float w1 = ((pc - p).x() * (pa - p).y() - (pc - p).y() * (pa - p).x()) / area;
      const float w2 = 1.0f - w0 - w1;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      const float depth = w0 * a.z() + w1 * b.z() + w2 * c.z();
      float& z = canvas.Depth(x, y);
      if (depth >= z) continue;
      z = depth;
      canvas.image.at<cv::Vec3b>(y, x) = {grey, grey, grey};
    }
}

// The coloured voxels as squares of their size, unless a nearer surface hides them.
void DrawVoxels(Canvas& canvas, const PointCloud& voxels, MapView view, float voxel_size) {
  const int half = std::max(1, static_cast<int>(std::round(0.5f * voxel_size * canvas.scale)));
  for (std::size_t i = 0; i < voxels.points.size(); ++i) {
    const Eigen::Vector3f q = ToView(voxels.points[i], view);
    const Eigen::Vector2f p = canvas.Pixel(q);
    const int cx = static_cast<int>(p.x()), cy = static_cast<int>(p.y());
    const Rgb& rgb = voxels.colors[i];
    for (int y = std::max(0, cy - half); y <= std::min(canvas.image.rows - 1, cy + half); ++y)
      for (int x = std::max(0, cx - half); x <= std::min(canvas.image.cols - 1, cx + half); ++x) {
        float& z = canvas.Depth(x, y);
        if (q.z() > z + 1.5f * voxel_size) continue;  // hidden behind nearer surface
        z = std::min(z, q.z());
        canvas.image.at<cv::Vec3b>(y, x) = {rgb[2], rgb[1], rgb[0]};
      }
  }
}

}  // namespace

cv::Mat RenderMapView(const Mesh& mesh, const PointCloud& voxels, MapView view, const MapRenderOptions& options) {
  if (mesh.vertices.empty() && voxels.points.empty()) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<Eigen::Vector3f> v(mesh.vertices.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = ToView(mesh.vertices[i], view);
  std::vector<Eigen::Vector3f> framed = v;
  for (const auto& p : voxels.points) framed.push_back(ToView(p, view));
  Canvas canvas = FramedCanvas(framed, options);
  const Eigen::Vector3f light = ToView(Eigen::Vector3f(0.3f, -0.5f, 1.0f).normalized(), view);
  for (const auto& t : mesh.triangles) DrawTriangle(canvas, v[t[0]], v[t[1]], v[t[2]], light);
  if (options.draw_voxels && !voxels.colors.empty()) DrawVoxels(canvas, voxels, view, options.voxel_size);
  return canvas.image;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) Fail("{}: cannot encode PNG", path);
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size()); });
}

}  // namespace confmap
