#include "confmap/tsdf/tsdf_integrator.h"

#include <cmath>

#include "confmap/core/error.h"
#include "confmap/tsdf/internal/projective_integrator.h"
#include "confmap/tsdf/internal/raycast_integrator.h"

namespace confmap {

const std::vector<std::pair<IntegratorKind, std::string>>& EnumNames<IntegratorKind>::Get() {
  static const std::vector<std::pair<IntegratorKind, std::string>> names{{IntegratorKind::kProjective, "projective"},
                                                                         {IntegratorKind::kRaycast, "raycast"}};
  return names;
}

const std::vector<std::pair<DistanceModel, std::string>>& EnumNames<DistanceModel>::Get() {
  static const std::vector<std::pair<DistanceModel, std::string>> names{{DistanceModel::kRay, "ray"},
                                                                        {DistanceModel::kPlane, "plane"}};
  return names;
}

void TsdfOptions::Validate(const std::string& context) const {
  auto positive = [&](float value, const char* name) {
    if (!(std::isfinite(value) && value > 0)) Fail("{}.{}: must be a positive number, got {}", context, name, value);
  };
  positive(voxel_size, "voxel_size");
  // Beyond these a map is no map: a 0.1 mm voxel allocates gigabytes for a metre of wall, and one of
  // tens of metres holds no surface a camera can see (and its grid overflows float at 1e30).
  if (!(voxel_size >= kMinVoxelSize && voxel_size <= kMaxVoxelSize))
    Fail("{}.voxel_size: must be between {} and {} m, got {}", context, kMinVoxelSize, kMaxVoxelSize, voxel_size);
  positive(max_depth, "max_depth");
  positive(max_weight, "max_weight");
  if (voxels_per_side < 2 || voxels_per_side > 64) Fail("{}.voxels_per_side: must be in [2, 64], got {}", context, voxels_per_side);
  // At most 32 voxels: every frame updates the whole band, so its work grows with τ³ per block.
  if (!(std::isfinite(truncation) && (truncation == 0 || (truncation >= voxel_size && truncation <= 32 * voxel_size))))
    Fail("{}.truncation: must be 0 (4 voxels) or between one and 32 voxels ({} to {} m), got {}", context, voxel_size,
         32 * voxel_size, truncation);
  if (depth_window < 0 || depth_window > 15) Fail("{}.depth_window: must be in [0, 15] pixels, got {}", context, depth_window);
  if (!(min_depth >= 0 && min_depth < max_depth))
    Fail("{}.min_depth: must be in [0, max_depth = {}), got {}", context, max_depth, min_depth);
  if (threads < 0) Fail("{}.threads: must be 0 (all cores) or positive, got {}", context, threads);
  if (!(std::isfinite(free_space_weight) && free_space_weight > 0))
    Fail("{}.free_space_weight: must be a positive weight, got {}", context, free_space_weight);
  if (!(std::isfinite(free_space_distance) && free_space_distance >= 0))
    Fail("{}.free_space_distance: must be 0 (the whole ray) or a positive number of metres, got {}", context,
         free_space_distance);
}

void DepthFrame::Validate() const {
  camera.Validate("depth frame camera");
  if (depth.type() != CV_32F) Fail("depth image: expected 32-bit float metres");
  if (depth.cols != camera.width || depth.rows != camera.height)
    Fail("depth image: size {}x{} does not match the camera's {}x{}", depth.cols, depth.rows, camera.width, camera.height);
  if (!confidence.empty() && (confidence.type() != CV_32F || confidence.size() != depth.size()))
    Fail("confidence image: expected 32-bit float of size {}x{}", depth.cols, depth.rows);
  if (!intensity.empty() && (intensity.type() != CV_8U || intensity.size() != depth.size()))
    Fail("intensity image: expected 8-bit grey of size {}x{}", depth.cols, depth.rows);
}

std::unique_ptr<TsdfIntegrator> MakeTsdfIntegrator(const TsdfOptions& options) {
  options.Validate();
  switch (options.integrator) {
    case IntegratorKind::kProjective:
      return std::make_unique<internal::ProjectiveIntegrator>(options);
    case IntegratorKind::kRaycast:
      return std::make_unique<internal::RaycastIntegrator>(options);
  }
  Fail("tsdf.integrator: unknown kind");
}

}  // namespace confmap
