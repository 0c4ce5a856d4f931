// A long dive with a memory cap: thousands of depth frames of the simulator's fjord seabed, flown
// in a lawnmower pattern that keeps seeing new seabed, fused through the Mapper with eviction on
// (--max-memory-mb N) or off (0). Prints, every 250 frames, the map's blocks in memory and in the
// spill file, its voxel memory and the process's resident memory, then one JSON line.
//   soak_bench [--max-memory-mb N] [--frames N] [--width W --height H]
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "confmap/core/timer.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/sim/worlds.h"

namespace {

double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Frame i of n: strips along x at y = −9, −6, …, 9, flown 2 m above the mean seabed and pitched
// 35° down towards the direction of travel.
confmap::Transform Pose(int i, int n) {
  constexpr int kStrips = 7;
  const double s = (i + 0.5) / n * kStrips;
  const int strip = std::min(kStrips - 1, static_cast<int>(s));
  const double t = s - strip;
  const bool forward = strip % 2 == 0;
  const double x = forward ? -5.0 + 50.0 * t : 45.0 - 50.0 * t;
  const double y = -9.0 + 3.0 * strip;
  const Eigen::Vector3d eye(x, y, -4.0);
  const double pitch = 35.0 * M_PI / 180.0;
  const Eigen::Vector3d look(forward ? std::cos(pitch) : -std::cos(pitch), 0.0, -std::sin(pitch));
  const Eigen::Vector3d right = look.cross(Eigen::Vector3d::UnitZ()).normalized();
  confmap::Transform T = confmap::Transform::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = look.cross(right);
  T.linear().col(2) = look;
  T.translation() = eye;
  return T;
}

}  // namespace

int main(int argc, char** argv) {
  double cap = 64;
  int frames = 4000, width = 160, height = 120;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--max-memory-mb") cap = std::atof(argv[i + 1]);
    else if (flag == "--frames") frames = std::atoi(argv[i + 1]);
    else if (flag == "--width") width = std::atoi(argv[i + 1]);
    else if (flag == "--height") height = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "soak_bench: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  const confmap::sim::World fjord = confmap::sim::MakeFjord(confmap::sim::FjordOptions{}, 1);
  const confmap::PinholeCamera camera{width / 2.0, width / 2.0, width / 2.0 - 0.5, height / 2.0 - 0.5, width, height};
  confmap::MapperOptions options;
  options.tsdf.max_depth = 4.0f;
  options.tsdf.distance = confmap::DistanceModel::kRay;
  options.tsdf.threads = 1;
  options.max_memory_mb = cap;
  confmap::Mapper mapper(options, camera);
  const std::string spill = (std::filesystem::temp_directory_path() / ("confmap_soak_" + std::to_string(::getpid()))).string();
  if (cap > 0) mapper.EnableEviction(spill);

  std::printf("# soak: %d frames %dx%d of the fjord, cap %s, eviction radius %.1f m\n", frames, width, height,
              cap > 0 ? (std::to_string(static_cast<int>(cap)) + " MiB").c_str() : "none",
              cap > 0 ? mapper.EvictionRadius() : 0.0);
  std::printf("%8s %10s %10s %12s %10s %12s\n", "frame", "resident", "spilled", "voxels_MiB", "rss_MiB", "ms/frame");
  nlohmann::json samples = nlohmann::json::array();
  double integration_ms = 0, rss_peak_late = 0;
  std::size_t evicted = 0, restored = 0;
  for (int i = 0; i < frames; ++i) {
    const confmap::Transform T = Pose(i, frames);
    confmap::DepthFrame frame;
    frame.depth = confmap::sim::RenderDepth(fjord.scene, camera, T);
    const confmap::MapperFrameStats s = mapper.IntegrateDepth(frame, T);
    integration_ms += s.integration_ms;
    evicted += s.blocks_evicted;
    restored += s.blocks_restored;
    if ((i + 1) % 250 == 0 || i + 1 == frames) {
      const double rss = ResidentMb();
      if (i + 1 > frames / 2) rss_peak_late = std::max(rss_peak_late, rss);
      std::printf("%8d %10zu %10zu %12.1f %10.1f %12.2f\n", i + 1, mapper.tsdf().size(), mapper.spilled_blocks(),
                  mapper.resident_mb(), rss, integration_ms / (i + 1));
      std::fflush(stdout);
      samples.push_back({{"frame", i + 1}, {"resident_blocks", mapper.tsdf().size()}, {"spilled_blocks", mapper.spilled_blocks()},
                         {"voxels_mb", mapper.resident_mb()}, {"rss_mb", rss}});
    }
  }
  const std::size_t total_blocks = mapper.tsdf().size() + mapper.spilled_blocks();
  nlohmann::json out = {{"frames", frames}, {"width", width}, {"height", height}, {"max_memory_mb", cap},
                        {"blocks_total", total_blocks}, {"blocks_evicted", evicted}, {"blocks_restored", restored},
                        {"peak_voxels_mb", mapper.peak_resident_mb()}, {"rss_peak_second_half_mb", rss_peak_late},
                        {"peak_rss_mb", confmap::PeakRssMb()}, {"integration_ms_per_frame", integration_ms / frames},
                        {"samples", samples}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
