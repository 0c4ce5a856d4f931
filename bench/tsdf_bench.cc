// TSDF integration and meshing on the 720×540 tank sequence: ms per frame for both integrators
// with 1 and 2 threads, mesh extraction time, memory per block and the mesh's exact error.
//   build/bench/tsdf_bench            (CONFMAP_BENCH_FRAMES=300 for the full sequence)
#include <benchmark/benchmark.h>

#include <cmath>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/mesh/marching_cubes.h"

namespace confmap::bench {
namespace {

const TankSequence& Sequence() {
  static const TankSequence seq = MakeTankSequence(BenchFrames(100));
  return seq;
}

TsdfOptions BenchOptions(IntegratorKind kind, int threads) {
  TsdfOptions o;
  o.voxel_size = 0.05f;
  o.truncation = 0.20f;
  o.max_depth = 6.0f;
  o.integrator = kind;
  o.threads = threads;
  return o;
}

void MeshErrorCounters(benchmark::State& state, const TsdfLayer& layer) {
  Timer timer;
  const Mesh mesh = ExtractMesh(layer, MeshOptions{});
  state.counters["mesh_s"] = timer.Seconds();
  double sum = 0;
  for (const auto& v : mesh.vertices) sum += std::abs(Sequence().scene.SignedDistance(v.cast<double>()));
  state.counters["mesh_mean_err_mm"] = 1e3 * sum / std::max<std::size_t>(1, mesh.vertices.size());
  state.counters["mesh_vertices"] = mesh.vertices.size();
}

void BM_Integrate(benchmark::State& state) {
  const auto kind = static_cast<IntegratorKind>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const TankSequence& seq = Sequence();
  const auto integrator = MakeTsdfIntegrator(BenchOptions(kind, threads));
  double seconds = 0;
  std::size_t frames = 0, voxels = 0;
  TsdfLayer layer(GridGeometry(0.05f, 16));
  for (auto _ : state) {
    layer = TsdfLayer(GridGeometry(0.05f, 16));
    Timer timer;
    for (const DepthFrame& f : seq.frames) voxels += integrator->Integrate(f, layer).voxels_updated;
    seconds += timer.Seconds();
    frames += seq.frames.size();
  }
  state.counters["ms_per_frame"] = 1e3 * seconds / frames;
  state.counters["voxel_updates_per_s"] = voxels / seconds;
  state.counters["blocks"] = layer.size();
  state.counters["kib_per_block"] = layer.geometry().voxels_per_block() * TsdfLayer::BytesPerVoxel() / 1024.0;
  state.counters["peak_rss_mb"] = PeakRssMb();
  MeshErrorCounters(state, layer);
  state.SetLabel(EnumToString(kind) + ", " + std::to_string(threads) + " thread(s)");
}

BENCHMARK(BM_Integrate)
    ->ArgsProduct({{static_cast<int>(IntegratorKind::kProjective), static_cast<int>(IntegratorKind::kRaycast)}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace confmap::bench

BENCHMARK_MAIN();
