// How much memory a map will need, told before the first frame. Owns: the estimate from the options
// and the camera's path, the memory the machine has free, and the refusal when the first exceeds
// the cap, so that `--voxel-size 0.002` stops with one line instead of dying of bad_alloc a minute in.
// Does not own: the blocks themselves (map/) or what a run does with the figure (jobs/dataset_run.h).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "confmap/core/camera.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

struct MapMemoryEstimate {
  std::size_t blocks = 0;      // TSDF blocks the map may allocate
  double megabytes = 0;        // their voxels (and the ESDF's, when enabled), MiB
  Eigen::Vector3d extent{0, 0, 0};  // metres: the camera path's bounding box grown by max_depth
};

// An upper estimate of the map a sequence builds. The map can only hold what the camera sees: the
// path's bounding box grown by max_depth on every side. Surfaces are taken to be that box's six
// faces, each a band of 2τ + one block thick (an enclosed tank or harbour basin; open water has
// fewer), and with free space allocated (the ESDF) the whole box, but never more than `frames` full
// views of max_depth each hold. `camera` sets the view's footprint.
MapMemoryEstimate EstimateMapMemory(const TsdfOptions& tsdf, bool free_space, bool esdf, const PinholeCamera& camera,
                                    const std::vector<Transform>& T_world_cam);

// MemAvailable of /proc/meminfo in MiB; 0 where it cannot be read.
double AvailableMemoryMb();

// Throws confmap::Error when the estimate exceeds `max_memory_mb` (0 = the memory available now),
// naming the voxel size, the extent and the option (`option`) that sets the cap.
void CheckMapMemory(const MapMemoryEstimate& estimate, const TsdfOptions& tsdf, double max_memory_mb,
                    const std::string& option);

}  // namespace confmap
