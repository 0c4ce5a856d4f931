// ESDF on the 720×540 tank sequence at 5 cm voxels, 2 m maximum distance: what free-space
// allocation adds to TSDF integration per frame, the batch ESDF of the whole map and the incremental
// update after every frame, for both variants on 1 and 2 threads. Wall and process CPU time. And
// the ESDF's error against the scene's exact signed distance on noisy depth (σ = 0.005·z²), in
// free space and inside obstacles.
//   build/bench/esdf_bench            (CONFMAP_BENCH_FRAMES=300 for the full sequence)
//   CONFMAP_BENCH_FRAMES=300 build/bench/esdf_bench --benchmark_filter=Accuracy
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_integrator.h"
#include "confmap/jobs/depth_fusion.h"
#include "confmap/sim/render.h"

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

// |ESDF − exact signed distance| (the truth clamped to ±max_distance) over the observed voxels.
struct ErrorQuantiles {
  std::vector<double> all, inside, outside;
  std::size_t inside_at_max = 0;  // inside voxels holding −max_distance where the truth is nearer

  static double Quantile(std::vector<double>& v, double q) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  }
};

ErrorQuantiles CompareWithScene(const EsdfLayer& esdf, const sim::Scene& scene, float max_distance) {
  const GridGeometry& g = esdf.geometry();
  ErrorQuantiles e;
  for (const BlockIndex& b : esdf.SortedIndices())
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const EsdfVoxel& v = esdf.Find(b)->voxel(i);
      if (!v.observed()) continue;
      const Eigen::Vector3f c = g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i)));
      const double truth = std::clamp(scene.SignedDistance(c.cast<double>()), -double(max_distance), double(max_distance));
      const double error = std::abs(v.distance - truth);
      e.all.push_back(error);
      (v.inside() ? e.inside : e.outside).push_back(error);
      e.inside_at_max += v.inside() && v.distance <= -max_distance && truth > -0.5 * max_distance;
    }
  return e;
}

// fuse-depth's TSDF defaults with free space on noisy depth, then the batch ESDF.
void BM_EsdfAccuracy(benchmark::State& state) {
  const auto variant = static_cast<EsdfVariant>(state.range(0));
  TsdfOptions o = DepthFusionOptions{}.tsdf;
  o.voxel_size = 0.05f;
  o.truncation = 0.20f;
  o.max_depth = 6.0f;
  o.allocate_free_space = true;
  const auto integrator = MakeTsdfIntegrator(o);
  TsdfLayer tsdf(GridGeometry(0.05f, 16));
  for (std::size_t k = 0; k < Sequence().frames.size(); ++k) {
    DepthFrame f = Sequence().frames[k];
    f.depth = sim::AddDepthNoise(f.depth, 0.005, 1000 + k);
    integrator->Integrate(f, tsdf);
  }
  EsdfLayer esdf(tsdf.geometry());
  for (auto _ : state) EsdfIntegrator(Esdf(variant, 0)).UpdateAll(tsdf, esdf);
  ErrorQuantiles e = CompareWithScene(esdf, Sequence().scene, 2.0f);
  state.counters["observed_voxels"] = e.all.size();
  state.counters["inside_voxels"] = e.inside.size();
  state.counters["inside_at_max"] = e.inside_at_max;
  state.counters["p50_mm"] = 1e3 * ErrorQuantiles::Quantile(e.all, 0.5);
  state.counters["p99_mm"] = 1e3 * ErrorQuantiles::Quantile(e.all, 0.99);
  state.counters["p99_inside_mm"] = 1e3 * ErrorQuantiles::Quantile(e.inside, 0.99);
  state.counters["p99_outside_mm"] = 1e3 * ErrorQuantiles::Quantile(e.outside, 0.99);
  state.SetLabel(EnumToString(variant) + ", noisy depth, " + std::to_string(Sequence().frames.size()) + " frames");
}

BENCHMARK(BM_EsdfAccuracy)
    ->Arg(static_cast<int>(EsdfVariant::kSite))
    ->Arg(static_cast<int>(EsdfVariant::kQuasiEuclidean))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace confmap::bench

BENCHMARK_MAIN();
