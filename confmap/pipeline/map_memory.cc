#include "confmap/pipeline/map_memory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "confmap/core/error.h"
#include "confmap/esdf/esdf_layer.h"

namespace confmap {

MapMemoryEstimate EstimateMapMemory(const TsdfOptions& tsdf, bool free_space, bool esdf, const PinholeCamera& camera,
                                    const std::vector<Transform>& T_world_cam) {
  MapMemoryEstimate e;
  if (T_world_cam.empty()) return e;
  Eigen::Vector3d lo = T_world_cam.front().translation(), hi = lo;
  for (const Transform& T : T_world_cam) {
    lo = lo.cwiseMin(T.translation());
    hi = hi.cwiseMax(T.translation());
  }
  const double reach = tsdf.max_depth;
  e.extent = (hi - lo).array() + 2 * reach;
  const double b = double(tsdf.voxel_size) * tsdf.voxels_per_side;
  const double band_blocks = 2.0 * tsdf.TruncationDistance() / b + 1.0;
  // One view: the image's footprint at max_depth (a wall filling it) and the pyramid in front of it.
  const double footprint = (camera.width * reach / camera.fx) * (camera.height * reach / camera.fy);
  const double frames = static_cast<double>(T_world_cam.size());
  double blocks;
  if (free_space) {
    const double box = e.extent.prod() / (b * b * b);
    const double views = frames * (footprint * reach / 3.0) / (b * b * b) + frames * footprint / (b * b) * band_blocks;
    blocks = std::min(box, views);
  } else {
    const Eigen::Vector3d x = e.extent;
    const double faces = 2.0 * (x.x() * x.y() + x.y() * x.z() + x.z() * x.x()) / (b * b) * band_blocks;
    const double views = frames * footprint / (b * b) * band_blocks;
    blocks = std::min(faces, views);
  }
  e.blocks = static_cast<std::size_t>(std::ceil(blocks));
  const double voxels = std::pow(double(tsdf.voxels_per_side), 3);
  const double bytes_per_block = voxels * (sizeof(TsdfVoxel) + (esdf ? sizeof(EsdfVoxel) : 0)) + 128;  // + hash entry
  e.megabytes = blocks * bytes_per_block / (1024.0 * 1024.0);
  return e;
}

double AvailableMemoryMb() {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream fields(line.substr(13));
    double kib = 0;
    if (fields >> kib) return kib / 1024.0;
  }
  return 0;
}

void CheckMapMemory(const MapMemoryEstimate& e, const TsdfOptions& tsdf, double max_memory_mb, const std::string& option) {
  if (!(max_memory_mb >= 0) || !std::isfinite(max_memory_mb))
    Fail("{}: must be 0 (the memory available) or a positive number of MiB, got {}", option, max_memory_mb);
  const bool available = max_memory_mb == 0;
  const double cap = available ? AvailableMemoryMb() : max_memory_mb;
  if (cap <= 0 || e.megabytes <= cap) return;
  const std::string limit = available ? fmt::format("the {:.0f} MiB available", cap)
                                      : fmt::format("the cap of {:.6g} MiB ({})", cap, option);
  Fail("tsdf.voxel_size {} m over a {:.0f} x {:.0f} x {:.0f} m extent needs up to {:.0f} MiB of map, more than {}; "
       "use larger voxels or a smaller max_depth{}",
       tsdf.voxel_size, e.extent.x(), e.extent.y(), e.extent.z(), e.megabytes, limit,
       available ? fmt::format(", or set {} if the estimate is too high", option) : std::string());
}

}  // namespace confmap
