// ESDF on the 720×540 tank sequence at 5 cm voxels, 2 m maximum distance: what free-space
// allocation adds to TSDF integration per frame, the batch ESDF of the whole map and the incremental
// update after every frame, for both variants on 1 and 2 threads. Wall and process CPU time. And
// the ESDF's error on noisy depth (σ = 0.005·z²), in free space and inside obstacles, against two
// truths: the scene's exact signed distance, and the distance to the surfaces some frame saw (the
// noiseless depth points), which no map can be asked to beat: the floor below the camera's track
// and the walls' top faces are in the first, never in the second.
//   build/bench/esdf_bench            (CONFMAP_BENCH_FRAMES=300 for the full sequence)
//   CONFMAP_BENCH_FRAMES=300 build/bench/esdf_bench --benchmark_filter=Accuracy
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <unordered_map>

#include <opencv2/flann.hpp>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_integrator.h"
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

// |ESDF − truth| (the truth clamped to ±max_distance) over the observed voxels.
struct ErrorQuantiles {
  std::vector<double> all, inside, outside;
  std::size_t inside_at_max = 0;  // inside voxels holding −max_distance where the truth is nearer

  void Add(const EsdfVoxel& v, double truth, float max_distance) {
    truth = std::clamp(truth, -double(max_distance), double(max_distance));
    const double error = std::abs(v.distance - truth);
    all.push_back(error);
    (v.inside() ? inside : outside).push_back(error);
    inside_at_max += v.inside() && v.distance <= -max_distance && truth > -0.5 * max_distance;
  }
  static double Quantile(std::vector<double>& v, double q) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  }
};

// The surface points the frames saw, without noise, one per 1 cm cell, in an exact k-d tree.
class SeenSurface {
 public:
  explicit SeenSurface(const TankSequence& seq) {
    std::unordered_map<std::uint64_t, Eigen::Vector3f> cells;
    for (const DepthFrame& f : seq.frames)
      for (int v = 0; v < f.depth.rows; ++v)
        for (int u = 0; u < f.depth.cols; ++u) {
          const float z = f.depth.at<float>(v, u);
          if (!(z > 0) || z > kMaxDepth) continue;
          const Eigen::Vector3f p = (f.T_world_cam * f.camera.Backproject(u, v, z)).cast<float>();
          const Eigen::Vector3i c = (p * 100.0f).array().floor().cast<int>();
          const auto bits = [](int x) { return std::uint64_t(static_cast<std::uint32_t>(x) & 0x1fffffu); };
          cells.emplace(bits(c.x()) << 42 | bits(c.y()) << 21 | bits(c.z()), p);
        }
    points_.create(static_cast<int>(cells.size()), 3, CV_32F);
    int i = 0;
    for (const auto& [key, p] : cells) {
      for (int k = 0; k < 3; ++k) points_.at<float>(i, k) = p[k];
      ++i;
    }
    tree_ = std::make_unique<cv::flann::GenericIndex<cvflann::L2_Simple<float>>>(points_, cvflann::KDTreeSingleIndexParams());
  }
  // Metres from each query point to the nearest seen surface point.
  std::vector<double> Distances(const std::vector<Eigen::Vector3f>& queries) const {
    cv::Mat q(static_cast<int>(queries.size()), 3, CV_32F), index(q.rows, 1, CV_32S), d2(q.rows, 1, CV_32F);
    for (int i = 0; i < q.rows; ++i)
      for (int k = 0; k < 3; ++k) q.at<float>(i, k) = queries[i][k];
    tree_->knnSearch(q, index, d2, 1, cvflann::SearchParams(-1));
    std::vector<double> d(q.rows);
    for (int i = 0; i < q.rows; ++i) d[i] = std::sqrt(d2.at<float>(i, 0));
    return d;
  }
  std::size_t size() const { return points_.rows; }

 private:
  static constexpr float kMaxDepth = 6.0f;  // the map's max_depth: farther points are not fused
  cv::Mat points_;
  std::unique_ptr<cv::flann::GenericIndex<cvflann::L2_Simple<float>>> tree_;
};

struct EsdfErrors {
  ErrorQuantiles scene, seen;
};

EsdfErrors CompareWithTruth(const EsdfLayer& esdf, const TankSequence& seq, float max_distance) {
  const GridGeometry& g = esdf.geometry();
  std::vector<const EsdfVoxel*> voxels;
  std::vector<Eigen::Vector3f> centres;
  for (const BlockIndex& b : esdf.SortedIndices())
    for (int i = 0; i < g.voxels_per_block(); ++i)
      if (esdf.Find(b)->voxel(i).observed()) {
        voxels.push_back(&esdf.Find(b)->voxel(i));
        centres.push_back(g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i))));
      }
  static const SeenSurface seen(seq);
  const std::vector<double> to_seen = seen.Distances(centres);
  EsdfErrors e;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const double sdf = seq.scene.SignedDistance(centres[i].cast<double>());
    e.scene.Add(*voxels[i], sdf, max_distance);
    e.seen.Add(*voxels[i], sdf < 0 ? -to_seen[i] : to_seen[i], max_distance);
  }
  return e;
}

void ReportErrors(benchmark::State& state, ErrorQuantiles& e, const std::string& truth) {
  state.counters[truth + "_p50_mm"] = 1e3 * ErrorQuantiles::Quantile(e.all, 0.5);
  state.counters[truth + "_p99_mm"] = 1e3 * ErrorQuantiles::Quantile(e.all, 0.99);
  state.counters[truth + "_p99_inside_mm"] = 1e3 * ErrorQuantiles::Quantile(e.inside, 0.99);
  state.counters[truth + "_p99_outside_mm"] = 1e3 * ErrorQuantiles::Quantile(e.outside, 0.99);
}

// The depth benchmarks' TSDF (BenchDepthTsdfOptions) with free space on noisy depth, then the batch ESDF.
void BM_EsdfAccuracy(benchmark::State& state) {
  const auto variant = static_cast<EsdfVariant>(state.range(0));
  TsdfOptions o = BenchDepthTsdfOptions();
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
  EsdfErrors e = CompareWithTruth(esdf, Sequence(), 2.0f);
  state.counters["observed_voxels"] = e.scene.all.size();
  state.counters["inside_voxels"] = e.scene.inside.size();
  state.counters["inside_at_max"] = e.scene.inside_at_max;
  ReportErrors(state, e.scene, "scene");
  ReportErrors(state, e.seen, "seen");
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
