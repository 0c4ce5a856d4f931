// The space a camera has already looked through. A stereo camera maps only what it sees texture
// in: open water gives no depth, so the map leaves it unobserved however often it is looked at,
// and a planner counting unobserved space would send the robot back to stare at it. ViewedSpace
// remembers, on a coarse grid, every cell within `range` in front of each flown view (up to the
// surfaces the map knows), so that the planner counts as new only space no view has reached.
// Owns: the viewed cells and marking a view's frustum. Does not own: the map (tsdf/) or the poses.
#pragma once

#include <string>
#include <unordered_set>

#include "confmap/core/camera.h"
#include "confmap/map/index.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

struct ViewedSpaceOptions {
  float range = 4.0f;      // metres in front of a view counted as looked at: where this water still gives depth
  float cell_size = 0.2f;  // metres: coarser than the rays' spacing at `range`, so a view leaves no gaps
  int rays_x = 64, rays_y = 48;

  void Validate(const std::string& context) const;
};

template <class V>
void VisitFields(V& v, ViewedSpaceOptions& o) {
  v("range", o.range);
  v("cell_size", o.cell_size);
  v("rays_x", o.rays_x);
  v("rays_y", o.rays_y);
}

class ViewedSpace {
 public:
  explicit ViewedSpace(const ViewedSpaceOptions& options = {});

  // Marks the cells along the view's rays up to `range`, each ray stopping where it meets a
  // surface of `tsdf` (observed, distance ≤ 0; voxels below min_weight are not surface).
  void AddView(const PinholeCamera& camera, const Transform& T_world_cam, const TsdfLayer& tsdf, float min_weight);

  bool Viewed(const Eigen::Vector3f& p) const { return cells_.count(CellOf(p)) != 0; }
  std::size_t cells() const { return cells_.size(); }
  const ViewedSpaceOptions& options() const { return options_; }

 private:
  GlobalVoxelIndex CellOf(const Eigen::Vector3f& p) const;

  ViewedSpaceOptions options_;
  std::unordered_set<GlobalVoxelIndex, GlobalVoxelIndexHash> cells_;
};

}  // namespace confmap
