// The simulator's cost: one 720×540 stereo pair of the tank rendered on 1 and 2 threads (what
// every simulated test and the demo pay per frame).
#include <benchmark/benchmark.h>

#include "confmap/sim/render.h"
#include "confmap/sim/trajectory.h"
#include "confmap/sim/worlds.h"

namespace {

void BM_RenderTankPair(benchmark::State& state) {
  using namespace confmap::sim;
  const World tank = MakeTank(TankOptions{}, 1);
  const CameraRig rig = MakeRig(CameraOptions{});
  ImageOptions o;
  o.threads = static_cast<int>(state.range(0));
  const confmap::Transform pose = LookPose({10, 1.5, 0.9}, -1.0, 0.28);
  uint64_t frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(RenderStereo(tank.scene, rig, pose, o, frame++));
  state.counters["pixels"] = static_cast<double>(rig.camera.width) * rig.camera.height;
}
BENCHMARK(BM_RenderTankPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
