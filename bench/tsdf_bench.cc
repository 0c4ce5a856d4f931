// TSDF integration and meshing on the 720×540 tank sequence: ms per frame for both integrators
// and both distance models, with 1 and 2 threads, on exact depth and on noisy depth (σ = 0.005·z²,
// deterministic), mesh extraction time, surface-voxel extraction time (the default neighbourhood
// confidence against the voxel-alone consistency), memory per block, the mesh's exact mean error and its
// completeness (share of the seen ground truth within 5 cm of the mesh).
//   build/bench/tsdf_bench            (CONFMAP_BENCH_FRAMES=300 for the full sequence)
//   build/bench/tsdf_bench --benchmark_filter=noisy   (the noisy-depth rows only)
#include <benchmark/benchmark.h>

#include <cmath>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/sim/render.h"
#include "confmap/sim/visibility.h"

namespace confmap::bench {
namespace {

constexpr double kNoise = 0.005;  // σ = kNoise·z², metres

const TankSequence& Sequence() {
  static const TankSequence seq = MakeTankSequence(BenchFrames(100));
  return seq;
}

const std::vector<DepthFrame>& NoisyFrames() {
  static const std::vector<DepthFrame> frames = [] {
    std::vector<DepthFrame> out = Sequence().frames;
    for (std::size_t k = 0; k < out.size(); ++k) out[k].depth = sim::AddDepthNoise(out[k].depth, kNoise, 1000 + k);
    return out;
  }();
  return frames;
}

// The part of the scene the exact depth saw within max_depth: what completeness is measured against.
const Mesh& SeenTruth() {
  static const Mesh seen = [] {
    const Mesh truth = sim::GroundTruthMesh(Sequence().scene, 0.05);
    sim::VisibilityMarker marker(truth);
    for (const DepthFrame& f : Sequence().frames) marker.Add(f.depth, f.camera, f.T_world_cam, 6.0);
    return marker.Seen();
  }();
  return seen;
}

enum Variant { kDefaults = 0, kInverseSquareAccumulate = 1, kNoSilhouetteGuard = 2 };

// The depth benchmarks' TSDF (BenchDepthTsdfOptions), with the integrator, distance model and thread count of the row.
TsdfOptions BenchOptions(IntegratorKind kind, DistanceModel distance, int threads, Variant variant) {
  TsdfOptions o = BenchDepthTsdfOptions();
  o.voxel_size = 0.05f;
  o.truncation = 0.20f;
  o.max_depth = 6.0f;
  o.integrator = kind;
  o.distance = distance;
  o.threads = threads;
  if (variant == kInverseSquareAccumulate) {
    o.weighting = Weighting::kInverseSquare;
    o.weight_update = WeightUpdate::kAccumulate;
  }
  o.silhouette_guard = variant != kNoSilhouetteGuard;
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
  state.counters["completeness"] = EvaluateMesh(mesh, SeenTruth(), 0.05).completeness;
  MeshOptions voxels;  // defaults: the neighbourhood confidence
  Timer neighbourhood;
  state.counters["surface_voxels"] = ExtractSurfaceVoxels(layer, voxels).points.size();
  state.counters["surface_voxels_s"] = neighbourhood.Seconds();
  voxels.voxel_confidence.mode = VoxelConfidenceMode::kConsistency;
  Timer consistency;
  ExtractSurfaceVoxels(layer, voxels);
  state.counters["surface_voxels_consistency_s"] = consistency.Seconds();
}

void BM_Integrate(benchmark::State& state) {
  const auto kind = static_cast<IntegratorKind>(state.range(0));
  const auto distance = static_cast<DistanceModel>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const bool noisy = state.range(3) != 0;
  const auto variant = static_cast<Variant>(state.range(4));
  const std::vector<DepthFrame>& frames = noisy ? NoisyFrames() : Sequence().frames;
  const TsdfOptions options = BenchOptions(kind, distance, threads, variant);
  const auto integrator = MakeTsdfIntegrator(options);
  double seconds = 0;
  std::size_t count = 0, voxels = 0;
  TsdfLayer layer(GridGeometry(0.05f, 16));
  for (auto _ : state) {
    layer = TsdfLayer(GridGeometry(0.05f, 16));
    Timer timer;
    for (const DepthFrame& f : frames) voxels += integrator->Integrate(f, layer).voxels_updated;
    seconds += timer.Seconds();
    count += frames.size();
  }
  state.counters["ms_per_frame"] = 1e3 * seconds / count;
  state.counters["voxel_updates_per_s"] = voxels / seconds;
  state.counters["blocks"] = layer.size();
  state.counters["kib_per_block"] = layer.geometry().voxels_per_block() * TsdfLayer::BytesPerVoxel() / 1024.0;
  state.counters["peak_rss_mb"] = PeakRssMb();
  MeshErrorCounters(state, layer);
  state.SetLabel(std::string(noisy ? "noisy, " : "exact, ") + EnumToString(kind) + ", " + EnumToString(distance) +
                 (variant == kInverseSquareAccumulate ? ", inverse_square + accumulate" : "") +
                 (variant == kNoSilhouetteGuard ? ", silhouette_guard off" : "") + ", " +
                 std::to_string(threads) + " thread(s)");
}

constexpr int kProjective = static_cast<int>(IntegratorKind::kProjective);
constexpr int kRaycast = static_cast<int>(IntegratorKind::kRaycast);
constexpr int kRay = static_cast<int>(DistanceModel::kRay);
constexpr int kPlane = static_cast<int>(DistanceModel::kPlane);

// Exact depth: both integrators and distance models, 1 and 2 threads.
BENCHMARK(BM_Integrate)
    ->Name("exact")
    ->ArgsProduct({{kProjective, kRaycast}, {kRay, kPlane}, {1, 2}, {0}, {kDefaults}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

// Noisy depth, one thread: the rows of the fusion bars (fuse-depth defaults, the merged integrator).
BENCHMARK(BM_Integrate)
    ->Name("noisy")
    ->ArgsProduct({{kProjective, kRaycast}, {kRay, kPlane}, {1}, {1}, {kDefaults}})
    ->Args({kRaycast, kRay, 1, 1, kInverseSquareAccumulate})
    ->Args({kProjective, kRay, 1, 1, kNoSilhouetteGuard})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace confmap::bench

BENCHMARK_MAIN();
