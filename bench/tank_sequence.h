// The benchmarks' input: the simulator's tank (sim::MakeTank, 40 × 6.45 × 1.5 m with its pipes,
// boxes and spheres), seen at 720×540 by a camera gliding along it, tilted 16° down, looking at a
// long wall and the floor. Depth frames are rendered from the analytic scene, which also gives the
// exact error of every mesh vertex.
#pragma once

#include <vector>

#include "confmap/sim/scene.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap::bench {

struct TankSequence {
  sim::Scene scene;
  PinholeCamera camera;
  std::vector<DepthFrame> frames;
};

// `frames` poses over one pass along the tank (and back along the other wall for the second half).
TankSequence MakeTankSequence(int frames, int width = 720, int height = 540);

// The TSDF the depth benchmarks time (docs/benchmarks.md's rows): the plain struct's options with
// distances along the ray, as depth is fused without stereo's weighting.
inline TsdfOptions BenchDepthTsdfOptions() {
  TsdfOptions o;
  o.distance = DistanceModel::kRay;
  return o;
}

// Frame count from CONFMAP_BENCH_FRAMES, else `fallback`.
int BenchFrames(int fallback);

}  // namespace confmap::bench
