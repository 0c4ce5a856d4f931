// Which part of the ground truth a trajectory actually saw. Owns: marking ground-truth mesh faces
// seen (unoccluded, within a range) from at least one frame, so that completeness is measured
// against what a map could possibly contain, not against walls no camera ever faced.
// Does not own: the ground-truth mesh itself (scene.h) or the metrics (eval/).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/core/mesh.h"

namespace confmap::sim {

class VisibilityMarker {
 public:
  // `mesh` is borrowed and must outlive the marker.
  explicit VisibilityMarker(const Mesh& mesh);

  // Marks every face whose centre projects into the frame, lies within max_range (metres along
  // the optical axis) and agrees with the frame's ground-truth z-depth (CV_32F, 0 = none) to
  // within 2 cm + 1% of the depth (not hidden behind something nearer).
  void Add(const cv::Mat& depth, const PinholeCamera& camera, const Transform& T_world_cam, double max_range);

  std::size_t seen_faces() const;
  // The faces seen so far, with their vertices (unused vertices dropped).
  Mesh Seen() const;

 private:
  const Mesh& mesh_;
  std::vector<Eigen::Vector3d> centres_;
  std::vector<uint8_t> seen_;
};

}  // namespace confmap::sim
