// ESDF on the 720×540 tank sequence at 5 cm voxels, 2 m maximum distance: what free-space
// allocation adds to TSDF integration per frame, the batch ESDF of the whole map and the incremental
// update after every frame, for both variants on 1 and 2 threads. Wall and process CPU time.
//   build/bench/esdf_bench            (CONFMAP_BENCH_FRAMES=300 for the full sequence)
#include <benchmark/benchmark.h>

#include <ctime>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_integrator.h"

namespace confmap::bench {
namespace {

const TankSequence& Sequence() {
  static const TankSequence seq = MakeTankSequence(BenchFrames(100));
  return seq;
}

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

TsdfOptions Tsdf(IntegratorKind kind, int free_space, int threads) {
  TsdfOptions o;
  o.voxel_size = 0.05f;
  o.truncation = 0.20f;
  o.max_depth = 6.0f;
  o.integrator = kind;
  o.allocate_free_space = free_space > 0;
  o.free_space_distance = free_space == 2 ? 2.0f : 0.0f;
  o.threads = threads;
  return o;
}

EsdfOptions Esdf(EsdfVariant variant, int threads) {
  EsdfOptions o;
  o.variant = variant;
  o.max_distance = 2.0f;
  o.threads = threads;
  return o;
}

const char* FreeSpaceName(int mode) { return mode == 0 ? "no free space" : mode == 1 ? "free space, whole ray" : "free space, 2 m"; }

std::size_t ObservedVoxels(const EsdfLayer& esdf) {
  std::size_t n = 0;
  for (const BlockIndex& b : esdf.SortedIndices())
    for (const EsdfVoxel& v : *esdf.Find(b)) n += v.observed();
  return n;
}

// The map the batch runs use: projective integration with free space along the whole ray.
const TsdfLayer& Map() {
  static const TsdfLayer layer = [] {
    TsdfLayer l(GridGeometry(0.05f, 16));
    const auto integrator = MakeTsdfIntegrator(Tsdf(IntegratorKind::kProjective, 1, 0));
    for (const DepthFrame& f : Sequence().frames) integrator->Integrate(f, l);
    return l;
  }();
  return layer;
}

void BM_IntegrateWithFreeSpace(benchmark::State& state) {
  const auto kind = static_cast<IntegratorKind>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const auto integrator = MakeTsdfIntegrator(Tsdf(kind, mode, threads));
  TsdfLayer layer(GridGeometry(0.05f, 16));
  Sequence();  // rendered once, outside the timing
  double wall = 0, cpu = 0;
  for (auto _ : state) {
    layer = TsdfLayer(GridGeometry(0.05f, 16));
    const double c0 = CpuSeconds();
    Timer timer;
    for (const DepthFrame& f : Sequence().frames) integrator->Integrate(f, layer);
    wall += timer.Seconds();
    cpu += CpuSeconds() - c0;
  }
  const double frames = Sequence().frames.size() * static_cast<double>(state.iterations());
  state.counters["ms_per_frame"] = 1e3 * wall / frames;
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu / frames;
  state.counters["blocks"] = layer.size();
  state.SetLabel(EnumToString(kind) + ", " + FreeSpaceName(mode) + ", " + std::to_string(threads) + " thread(s)");
}

BENCHMARK(BM_IntegrateWithFreeSpace)
    ->ArgsProduct({{static_cast<int>(IntegratorKind::kProjective), static_cast<int>(IntegratorKind::kRaycast)}, {0, 1, 2}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

void BM_EsdfBatch(benchmark::State& state) {
  const auto variant = static_cast<EsdfVariant>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const TsdfLayer& map = Map();
  const EsdfIntegrator integrator(Esdf(variant, threads));
  EsdfLayer esdf(map.geometry());
  EsdfStats stats;
  double wall = 0, cpu = 0;
  for (auto _ : state) {
    const double c0 = CpuSeconds();
    Timer timer;
    stats = integrator.UpdateAll(map, esdf);
    wall += timer.Seconds();
    cpu += CpuSeconds() - c0;
  }
  state.counters["batch_s"] = wall / state.iterations();
  state.counters["cpu_s"] = cpu / state.iterations();
  state.counters["blocks"] = esdf.size();
  state.counters["observed_voxels"] = ObservedVoxels(esdf);
  state.counters["voxels_lowered"] = stats.voxels_lowered;
  state.counters["kib_per_block"] = esdf.geometry().voxels_per_block() * EsdfLayer::BytesPerVoxel() / 1024.0;
  state.SetLabel(EnumToString(variant) + ", " + std::to_string(threads) + " thread(s), " +
                 std::to_string(Sequence().frames.size()) + " frames");
}

BENCHMARK(BM_EsdfBatch)
    ->ArgsProduct({{static_cast<int>(EsdfVariant::kSite), static_cast<int>(EsdfVariant::kQuasiEuclidean)}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();

void BM_EsdfIncremental(benchmark::State& state) {
  const auto variant = static_cast<EsdfVariant>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const auto tsdf_integrator = MakeTsdfIntegrator(Tsdf(IntegratorKind::kProjective, 1, threads));
  const EsdfIntegrator integrator(Esdf(variant, threads));
  TsdfLayer tsdf(GridGeometry(0.05f, 16));
  EsdfLayer esdf(tsdf.geometry());
  Sequence();
  double wall = 0, cpu = 0, worst = 0;
  std::size_t changed = 0, raised = 0;
  for (auto _ : state) {
    tsdf = TsdfLayer(GridGeometry(0.05f, 16));
    esdf = EsdfLayer(tsdf.geometry());
    for (const DepthFrame& f : Sequence().frames) {
      tsdf_integrator->Integrate(f, tsdf);
      const double c0 = CpuSeconds();
      Timer timer;
      const EsdfStats stats = integrator.Update(tsdf, esdf);
      const double s = timer.Seconds();
      wall += s;
      cpu += CpuSeconds() - c0;
      worst = std::max(worst, s);
      changed += stats.tsdf_blocks;
      raised += stats.voxels_raised;
    }
  }
  const double frames = Sequence().frames.size() * static_cast<double>(state.iterations());
  state.counters["ms_per_frame"] = 1e3 * wall / frames;
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu / frames;
  state.counters["worst_frame_ms"] = 1e3 * worst;
  state.counters["changed_blocks_per_frame"] = changed / frames;
  state.counters["raised_voxels_per_frame"] = raised / frames;
  state.counters["blocks"] = esdf.size();
  state.SetLabel(EnumToString(variant) + ", " + std::to_string(threads) + " thread(s)");
}

BENCHMARK(BM_EsdfIncremental)
    ->ArgsProduct({{static_cast<int>(EsdfVariant::kSite), static_cast<int>(EsdfVariant::kQuasiEuclidean)}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace confmap::bench

BENCHMARK_MAIN();
