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

}  // namespace

cv::Mat RenderMapView(const Mesh& mesh, const PointCloud& voxels, MapView view, const MapRenderOptions& options) {
  if (mesh.vertices.empty() && voxels.points.empty()) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(255, 255, 255));
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  std::vector<Eigen::Vector3f> v(mesh.vertices.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i] = ToView(mesh.vertices[i], view);
    lo = lo.cwiseMin(v[i]);
    hi = hi.cwiseMax(v[i]);
  }
  for (const auto& p : voxels.points) {
    const Eigen::Vector3f q = ToView(p, view);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const float margin = 0.02f * std::max(hi.x() - lo.x(), hi.y() - lo.y()) + options.voxel_size;
  lo.head<2>().array() -= margin;
  hi.head<2>().array() += margin;
  const float scale = options.width / std::max(hi.x() - lo.x(), 1e-3f);  // pixels per metre
  const int height = std::clamp(static_cast<int>(std::ceil((hi.y() - lo.y()) * scale)), 16, 8 * options.width);
  cv::Mat image(height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<float> zbuffer(static_cast<std::size_t>(height) * options.width, std::numeric_limits<float>::infinity());
  auto px = [&](const Eigen::Vector3f& q) { return Eigen::Vector2f((q.x() - lo.x()) * scale, (q.y() - lo.y()) * scale); };
  const Eigen::Vector3f light = ToView(Eigen::Vector3f(0.3f, -0.5f, 1.0f).normalized(), view);

  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f& a = v[t[0]];
    const Eigen::Vector3f& b = v[t[1]];
    const Eigen::Vector3f& c = v[t[2]];
    // ToView is a rotation, so winding is kept; the viewer looks along +depth.
    const Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.z() >= 0) continue;  // facing away
    const float shade = 70.0f + 170.0f * std::abs(n.normalized().dot(light));
    const Eigen::Vector2f pa = px(a), pb = px(b), pc = px(c);
    const float area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
    if (std::abs(area) < 1e-12f) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
    const int x1 = std::min(options.width - 1, static_cast<int>(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2f p(x + 0.5f, y + 0.5f);
        const float w0 = ((pb - p).x() * (pc - p).y() - (pb - p).y() * (pc - p).x()) / area;
        const float w1 = ((pc - p).x() * (pa - p).y() - (pc - p).y() * (pa - p).x()) / area;
        const float w2 = 1.0f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float depth = w0 * a.z() + w1 * b.z() + w2 * c.z();
        float& z = zbuffer[static_cast<std::size_t>(y) * options.width + x];
        if (depth >= z) continue;
        z = depth;
        const auto g = static_cast<uint8_t>(shade);
        image.at<cv::Vec3b>(y, x) = {g, g, g};
      }
  }

  if (options.draw_voxels && !voxels.colors.empty()) {
    const int half = std::max(1, static_cast<int>(std::round(0.5f * options.voxel_size * scale)));
    for (std::size_t i = 0; i < voxels.points.size(); ++i) {
      const Eigen::Vector3f q = ToView(voxels.points[i], view);
      const Eigen::Vector2f p = px(q);
      const int cx = static_cast<int>(p.x()), cy = static_cast<int>(p.y());
      const Rgb& rgb = voxels.colors[i];
      for (int y = std::max(0, cy - half); y <= std::min(height - 1, cy + half); ++y)
        for (int x = std::max(0, cx - half); x <= std::min(options.width - 1, cx + half); ++x) {
          float& z = zbuffer[static_cast<std::size_t>(y) * options.width + x];
          if (q.z() > z + 1.5f * options.voxel_size) continue;  // hidden behind nearer surface
          z = std::min(z, q.z());
          image.at<cv::Vec3b>(y, x) = {rgb[2], rgb[1], rgb[0]};
        }
    }
  }
  return image;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) Fail("{}: cannot encode PNG", path);
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size()); });
}

}  // namespace confmap
