// confmap's TSDF against Open3D's VoxelBlockGrid (Debian's libopen3d-dev) on the same 300-frame
// noisy depth sequence (the tank at 720×540, σ = 0.005·z², as tsdf_bench's noisy rows), one thread
// each, in one process: the whole process is pinned to one CPU, so neither OpenMP nor TBB inside
// Open3D can use a second one. Both grids: 5 cm voxels, 16³ blocks, τ = 0.2 m, 6 m range. Each
// integrates every frame once per round; the figure is the fastest round's ms per frame.
//   build/bench/tsdf_peer_bench [--frames N] [--rounds R]
// prints ms/frame for both, their ratio, and each mesh's mean error against the analytic scene and
// completeness (5 cm) against what the exact depth saw. Open3D's grid holds float distances and
// weights (its weights count frames), and its mesh is taken at weight ≥ 1; confmap's with the
// fuse-depth mesh defaults.
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <open3d/core/Tensor.h>
#include <open3d/t/geometry/Image.h>
#include <open3d/t/geometry/TriangleMesh.h>
#include <open3d/t/geometry/VoxelBlockGrid.h>

#include "bench/tank_sequence.h"
#include "confmap/core/timer.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/sim/render.h"
#include "confmap/sim/visibility.h"

namespace {

using namespace confmap;
namespace o3c = open3d::core;
namespace o3g = open3d::t::geometry;

constexpr float kVoxel = 0.05f, kTruncation = 0.20f, kMaxDepth = 6.0f;

struct MeshScore {
  double mean_error_mm = 0, completeness = 0;
  std::size_t vertices = 0;
};

MeshScore Score(const Mesh& mesh, const sim::Scene& scene, const Mesh& seen) {
  MeshScore s;
  double sum = 0;
  for (const auto& v : mesh.vertices) sum += std::abs(scene.SignedDistance(v.cast<double>()));
  s.vertices = mesh.vertices.size();
  s.mean_error_mm = 1e3 * sum / std::max<std::size_t>(1, s.vertices);
  s.completeness = EvaluateMesh(mesh, seen, 0.05).completeness;
  return s;
}

o3c::Tensor Intrinsic(const PinholeCamera& c) {
  return o3c::Tensor::Init<double>({{c.fx, 0, c.cx}, {0, c.fy, c.cy}, {0, 0, 1}});
}

// World to camera, as Open3D's extrinsic.
o3c::Tensor Extrinsic(const Transform& T_world_cam) {
  const Eigen::Matrix4d T_cam_world = T_world_cam.inverse().matrix();
  std::vector<double> values(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) values[4 * r + c] = T_cam_world(r, c);
  return o3c::Tensor(values, {4, 4}, o3c::Float64);
}

// Depth in metres as an Open3D float image; invalid (NaN) pixels as 0, which it skips.
o3g::Image DepthImage(const cv::Mat& depth) {
  o3c::Tensor t({depth.rows, depth.cols, 1}, o3c::Float32);
  float* out = t.GetDataPtr<float>();
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const float d = depth.at<float>(y, x);
      out[y * depth.cols + x] = std::isfinite(d) ? d : 0.0f;
    }
  return o3g::Image(t);
}

Mesh ToMesh(const o3g::TriangleMesh& m) {
  Mesh out;
  if (!m.HasVertexPositions()) return out;
  const o3c::Tensor v = m.GetVertexPositions().To(o3c::Float32).Contiguous();
  const float* p = v.GetDataPtr<float>();
  for (int64_t i = 0; i < v.GetLength(); ++i) out.vertices.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  if (m.HasTriangleIndices()) {
    const o3c::Tensor t = m.GetTriangleIndices().To(o3c::Int64).Contiguous();
    const int64_t* q = t.GetDataPtr<int64_t>();
    for (int64_t i = 0; i < t.GetLength(); ++i)
      out.triangles.emplace_back(static_cast<int>(q[3 * i]), static_cast<int>(q[3 * i + 1]), static_cast<int>(q[3 * i + 2]));
  }
  return out;
}

// Open3D 0.16's mesh extraction asserts that no voxel index it looks up is 0, but 0 is the first
// voxel of the block in the first buffer slot (isl-org/Open3D#7535), so a surface there stops the
// process. An empty block far outside the scene takes that slot first.
void ReserveFirstSlot(o3g::VoxelBlockGrid& grid) {
  const o3c::Tensor far = o3c::Tensor::Init<int32_t>({{100000, 100000, 100000}});
  auto [slots, masks] = grid.GetHashMap().Activate(far);
  const int64_t slot = slots.To(o3c::Int64).Flatten()[0].Item<int64_t>();
  grid.GetAttribute("weight").Slice(0, slot, slot + 1).Fill(0.0f);
  grid.GetAttribute("tsdf").Slice(0, slot, slot + 1).Fill(1.0f);
  (void)masks;
}

// confmap: the depth benchmarks' TSDF (projective, ray distances), one thread. Returns the fastest
// round's seconds; `layer` holds the last round's map.
double TimeConfmap(const std::vector<DepthFrame>& frames, int rounds, TsdfLayer& layer) {
  TsdfOptions options = bench::BenchDepthTsdfOptions();
  options.voxel_size = kVoxel;
  options.truncation = kTruncation;
  options.max_depth = kMaxDepth;
  options.integrator = IntegratorKind::kProjective;
  options.distance = DistanceModel::kRay;
  options.threads = 1;
  const auto integrator = MakeTsdfIntegrator(options);
  double best = 1e30;
  for (int r = 0; r < rounds; ++r) {
    layer = TsdfLayer(GridGeometry(kVoxel, 16));
    Timer timer;
    for (const DepthFrame& f : frames) integrator->Integrate(f, layer);
    best = std::min(best, timer.Seconds());
  }
  return best;
}

// Open3D on the same frames, as its tensors made before the clock starts. As TimeConfmap.
double TimeOpen3d(const std::vector<DepthFrame>& frames, const PinholeCamera& camera, int rounds,
                  o3g::VoxelBlockGrid& grid) {
  std::vector<o3g::Image> depths;
  std::vector<o3c::Tensor> extrinsics;
  for (const DepthFrame& f : frames) {
    depths.push_back(DepthImage(f.depth));
    extrinsics.push_back(Extrinsic(f.T_world_cam));
  }
  const o3c::Tensor intrinsic = Intrinsic(camera);
  const float multiplier = kTruncation / kVoxel;
  double best = 1e30;
  for (int r = 0; r < rounds; ++r) {
    grid = o3g::VoxelBlockGrid({"tsdf", "weight"}, {o3c::Float32, o3c::Float32}, {{1}, {1}}, kVoxel, 16, 40000,
                               o3c::Device("CPU:0"));
    ReserveFirstSlot(grid);
    Timer timer;
    for (std::size_t k = 0; k < depths.size(); ++k) {
      const o3c::Tensor blocks =
          grid.GetUniqueBlockCoordinates(depths[k], intrinsic, extrinsics[k], 1.0f, kMaxDepth, multiplier);
      grid.Integrate(blocks, depths[k], intrinsic, extrinsics[k], 1.0f, kMaxDepth, multiplier);
    }
    best = std::min(best, timer.Seconds());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = bench::BenchFrames(300), rounds = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--rounds")) rounds = std::atoi(argv[i + 1]);
  }
  // One CPU for the process, before any thread pool starts.
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(0, &one);
  if (sched_setaffinity(0, sizeof(one), &one) != 0) std::fprintf(stderr, "tsdf_peer_bench: could not pin to CPU 0\n");

  const bench::TankSequence seq = bench::MakeTankSequence(frames);
  std::vector<DepthFrame> noisy = seq.frames;
  for (std::size_t k = 0; k < noisy.size(); ++k) noisy[k].depth = sim::AddDepthNoise(noisy[k].depth, 0.005, 1000 + k);
  const Mesh truth = sim::GroundTruthMesh(seq.scene, 0.05);
  sim::VisibilityMarker marker(truth);
  for (const DepthFrame& f : seq.frames) marker.Add(f.depth, f.camera, f.T_world_cam, kMaxDepth);
  const Mesh seen = marker.Seen();

  TsdfLayer layer(GridGeometry(kVoxel, 16));
  const double confmap_s = TimeConfmap(noisy, rounds, layer);
  const MeshScore ours = Score(ExtractMesh(layer, MeshOptions{}), seq.scene, seen);
  o3g::VoxelBlockGrid grid;
  const double open3d_s = TimeOpen3d(noisy, seq.camera, rounds, grid);
  const double n = static_cast<double>(noisy.size());
  std::printf("ms/frame: confmap %.2f, Open3D %.2f; ratio confmap / Open3D: %.3f (%d frames, fastest of %d rounds)\n",
              1e3 * confmap_s / n, 1e3 * open3d_s / n, confmap_s / open3d_s, static_cast<int>(n), rounds);
  std::fflush(stdout);
  const MeshScore theirs = Score(ToMesh(grid.ExtractTriangleMesh(1.0f)), seq.scene, seen);

  std::printf("%-26s %10s %14s %12s %10s\n", "grid (one thread)", "ms/frame", "mean error mm", "completeness",
              "vertices");
  std::printf("%-26s %10.2f %14.2f %12.4f %10zu\n", "confmap projective", 1e3 * confmap_s / n, ours.mean_error_mm,
              ours.completeness, ours.vertices);
  std::printf("%-26s %10.2f %14.2f %12.4f %10zu\n", "Open3D VoxelBlockGrid", 1e3 * open3d_s / n,
              theirs.mean_error_mm, theirs.completeness, theirs.vertices);
  return 0;
}
