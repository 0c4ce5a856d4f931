#include "confmap/sim/visibility.h"

#include <cmath>

#include "confmap/core/parallel.h"

namespace confmap::sim {

VisibilityMarker::VisibilityMarker(const Mesh& mesh) : mesh_(mesh), seen_(mesh.triangles.size(), 0) {
  centres_.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    centres_.push_back((mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]).cast<double>() / 3.0);
}

void VisibilityMarker::Add(const cv::Mat& depth, const PinholeCamera& camera, const Transform& T_world_cam,
                           double max_range) {
  const Transform T_cam_world = T_world_cam.inverse();
  constexpr std::size_t kChunk = 4096;
  ParallelFor((centres_.size() + kChunk - 1) / kChunk, 0, [&](std::size_t chunk) {
    const std::size_t end = std::min(centres_.size(), (chunk + 1) * kChunk);
    for (std::size_t i = chunk * kChunk; i < end; ++i) {
      if (seen_[i]) continue;
      const Eigen::Vector3d p = T_cam_world * centres_[i];
      if (p.z() <= 1e-6 || p.z() > max_range) continue;
      const Eigen::Vector2d uv = camera.Project(p);
      if (!camera.Contains(uv.x(), uv.y())) continue;
      const float z = depth.at<float>(static_cast<int>(std::lround(uv.y())), static_cast<int>(std::lround(uv.x())));
      if (z > 0 && std::abs(z - p.z()) < 0.02 + 0.01 * p.z()) seen_[i] = 1;
    }
  });
}

std::size_t VisibilityMarker::seen_faces() const {
  std::size_t n = 0;
  for (uint8_t s : seen_) n += s;
  return n;
}

Mesh VisibilityMarker::Seen() const {
  Mesh out;
  std::vector<int> remap(mesh_.vertices.size(), -1);
  for (std::size_t f = 0; f < mesh_.triangles.size(); ++f) {
    if (!seen_[f]) continue;
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      const int v = mesh_.triangles[f][k];
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh_.vertices[v]);
        if (!mesh_.normals.empty()) out.normals.push_back(mesh_.normals[v]);
        if (!mesh_.colors.empty()) out.colors.push_back(mesh_.colors[v]);
        if (!mesh_.confidence.empty()) out.confidence.push_back(mesh_.confidence[v]);
      }
      tri[k] = remap[v];
    }
    out.triangles.push_back(tri);
  }
  return out;
}

}  // namespace confmap::sim
