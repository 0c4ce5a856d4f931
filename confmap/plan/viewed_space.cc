#include "confmap/plan/viewed_space.h"

#include <cmath>

#include "confmap/core/error.h"

namespace confmap {

void ViewedSpaceOptions::Validate(const std::string& context) const {
  if (!(range > 0)) Fail("{}.range: must be positive metres, got {}", context, range);
  if (!(cell_size > 0)) Fail("{}.cell_size: must be positive metres, got {}", context, cell_size);
  if (rays_x < 1 || rays_y < 1) Fail("{}.rays_x, rays_y: must be at least 1, got {} and {}", context, rays_x, rays_y);
}

ViewedSpace::ViewedSpace(const ViewedSpaceOptions& options) : options_(options) { options_.Validate("planner.viewed"); }

GlobalVoxelIndex ViewedSpace::CellOf(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f c = p / options_.cell_size;
  return {static_cast<int64_t>(std::floor(c.x())), static_cast<int64_t>(std::floor(c.y())),
          static_cast<int64_t>(std::floor(c.z()))};
}

void ViewedSpace::AddView(const PinholeCamera& camera, const Transform& T_world_cam, const TsdfLayer& tsdf,
                          float min_weight) {
  const GridGeometry& g = tsdf.geometry();
  const Eigen::Vector3f origin = T_world_cam.translation().cast<float>();
  const float step = 0.5f * options_.cell_size;
  for (int j = 0; j < options_.rays_y; ++j)
    for (int i = 0; i < options_.rays_x; ++i) {
      const double u = (i + 0.5) * camera.width / options_.rays_x - 0.5;
      const double v = (j + 0.5) * camera.height / options_.rays_y - 0.5;
      const Eigen::Vector3f direction = (T_world_cam.linear() * camera.Ray(u, v)).normalized().cast<float>();
      for (float t = step; t <= options_.range; t += step) {
        const Eigen::Vector3f p = origin + t * direction;
        const TsdfVoxel* voxel = tsdf.FindVoxel(g.VoxelOf(p));
        if (voxel && voxel->weight >= min_weight && !voxel->free_space && voxel->distance <= 0.0f) break;
        cells_.insert(CellOf(p));
      }
    }
}

}  // namespace confmap
