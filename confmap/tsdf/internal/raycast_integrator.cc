#include "confmap/tsdf/internal/raycast_integrator.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "confmap/core/parallel.h"
#include "confmap/tsdf/internal/block_set.h"
#include "confmap/tsdf/internal/frame_geometry.h"
#include "confmap/tsdf/internal/surface_normal.h"

namespace confmap::internal {
namespace {

// The measured points that fall into one voxel: one ray is cast to their weighted mean and stands
// for all of them (Voxblox merged), so it carries their summed weight.
struct Bundle {
  Eigen::Vector3d point_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d weighted_point_sum = Eigen::Vector3d::Zero();  // by each point's own weight
  double point_weight_sum = 0;
  double depth_sum = 0, confidence_sum = 0, intensity_sum = 0;
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();  // world frame
  int count = 0;
};

struct VoxelUpdate {
  TsdfBlock* block;
  int linear;
  float sdf, weight, confidence_weight, intensity;
  int points;
};

// ⌊x⌋ without a call to floorf (x86-64's baseline has no rounding instruction); |x| < 2^62.
inline int64_t FloorToInt(float x) {
  const auto i = static_cast<int64_t>(x);
  return i - (static_cast<float>(i) > x);
}

// The frame's valid points bundled per voxel, in pixel order of each bundle's first point.
std::vector<Bundle> BundlePoints(const DepthFrame& frame, const GridGeometry& g, const TsdfOptions& o) {
  const PinholeCamera& cam = frame.camera;
  std::vector<Bundle> bundles;
  VoxelIndexMap bundle_of(static_cast<std::size_t>(cam.width) * cam.height / 16);
  const bool has_confidence = !frame.confidence.empty(), has_intensity = !frame.intensity.empty();
  const bool has_normals = o.distance == DistanceModel::kPlane;
  const DepthNormals normals(frame.depth, frame.camera, o.min_depth, o.max_depth);
  const Eigen::Matrix3d R_wc = frame.T_world_cam.rotation();
  // A pixel's world point is z·ray + t, with the world-frame ray R·((u − cx)/fx, (v − cy)/fy, 1)
  // built from per-column and per-row parts, in float like the voxel grid.
  const Eigen::Matrix3f R = R_wc.cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  std::vector<Eigen::Vector3f> column_part(cam.width);
  for (int u = 0; u < cam.width; ++u) column_part[u] = R.col(0) * static_cast<float>((u - cam.cx) / cam.fx);
  const float inv_mu = 1.0f / g.voxel_size();
  // Neighbouring pixels mostly land in the same voxel (a 5 cm voxel spans 8 pixels at 2.25 m and
  // f = 360 px), so the previous pixel's bundle is tried before the table.
  GlobalVoxelIndex last_voxel{INT32_MIN, 0, 0};
  std::size_t last_bundle = 0;
  for (int v = 0; v < cam.height; ++v) {
    const float* depth_row = frame.depth.ptr<float>(v);
    const float* confidence_row = has_confidence ? frame.confidence.ptr<float>(v) : nullptr;
    const Eigen::Vector3f row_part = R.col(1) * static_cast<float>((v - cam.cy) / cam.fy) + R.col(2);
    for (int u = 0; u < cam.width; ++u) {
      const float z = depth_row[u];
      if (!(z >= o.min_depth && z <= o.max_depth)) continue;
      const float c = has_confidence ? confidence_row[u] : 1.0f;
      if (!(c >= 0.0f)) continue;
      const Eigen::Vector3f qf = (row_part + column_part[u]) * z + t;
      const GlobalVoxelIndex voxel{FloorToInt(qf.x() * inv_mu), FloorToInt(qf.y() * inv_mu), FloorToInt(qf.z() * inv_mu)};
      if (!(voxel == last_voxel)) {
        bool inserted;
        last_bundle = bundle_of.TryEmplace(voxel, static_cast<uint32_t>(bundles.size()), inserted);
        if (inserted) bundles.emplace_back();
        last_voxel = voxel;
      }
      Bundle& b = bundles[last_bundle];
      const Eigen::Vector3d q = qf.cast<double>();
      // A point's own weight: the weighting at the surface, where the voxel's pixel is the point's.
      const double point_weight = ComputeWeight(o.weighting, WeightInputs{0.0f, o.TruncationDistance(), g.voxel_size(), z, c, c});
      b.point_sum += q;
      b.weighted_point_sum += point_weight * q;
      b.point_weight_sum += point_weight;
      b.depth_sum += z;
      b.confidence_sum += c;
      float n[3];
      if (has_normals && normals.At(u, v, n)) b.normal_sum += R_wc * Eigen::Vector3d(n[0], n[1], n[2]);
      b.intensity_sum += has_intensity ? frame.intensity.ptr<uint8_t>(v)[u] : 0;
      ++b.count;
    }
  }
  return bundles;
}

// The voxels a segment crosses, in order (Amanatides–Woo), in voxel units: the segment runs from
// `start` (t = 0) to `end` (t = 1).
class VoxelWalk {
 public:
  VoxelWalk(const Eigen::Vector3f& start, const Eigen::Vector3f& end) : start_(start), d_(end - start) {
    for (int k = 0; k < 3; ++k) {
      step_[k] = d_[k] > 0 ? 1 : (d_[k] < 0 ? -1 : 0);
      t_delta_[k] = step_[k] != 0 ? std::abs(1.0f / d_[k]) : INFINITY;
    }
    Enter(start.array().floor().cast<int64_t>());
  }

  const Eigen::Matrix<int64_t, 3, 1>& voxel() const { return cur_; }

  // To the next voxel; false past the end.
  bool Next() {
    const int axis = t_max_[0] < t_max_[1] ? (t_max_[0] < t_max_[2] ? 0 : 2) : (t_max_[1] < t_max_[2] ? 1 : 2);
    if (t_max_[axis] > 1.0f) return false;
    cur_[axis] += step_[axis];
    t_max_[axis] += t_delta_[axis];
    return true;
  }

  // Where the segment leaves the box of voxels [lo, lo + n) per axis, and along which axis.
  float ExitOf(const Eigen::Matrix<int64_t, 3, 1>& lo, int n, int& axis) const {
    float t = INFINITY;
    axis = 0;
    for (int k = 0; k < 3; ++k) {
      if (step_[k] == 0) continue;
      const float boundary = static_cast<float>(step_[k] > 0 ? lo[k] + n : lo[k]);
      const float tk = (boundary - start_[k]) / d_[k];
      if (tk < t) t = tk, axis = k;
    }
    return t;
  }

  // Jumps to the first voxel past the box's face that the segment leaves through at t (ExitOf).
  void JumpOut(const Eigen::Matrix<int64_t, 3, 1>& lo, int n, int axis, float t) {
    Eigen::Matrix<int64_t, 3, 1> next = (start_ + d_ * t).array().floor().cast<int64_t>();
    for (int k = 0; k < 3; ++k) next[k] = std::clamp<int64_t>(next[k], lo[k], lo[k] + n - 1);
    next[axis] = step_[axis] > 0 ? lo[axis] + n : lo[axis] - 1;
    Enter(next);
  }

 private:
  void Enter(const Eigen::Matrix<int64_t, 3, 1>& voxel) {
    cur_ = voxel;
    for (int k = 0; k < 3; ++k) {
      const float boundary = static_cast<float>(step_[k] > 0 ? cur_[k] + 1 : cur_[k]);
      t_max_[k] = step_[k] != 0 ? (boundary - start_[k]) / d_[k] : INFINITY;
    }
  }

  Eigen::Vector3f start_, d_;
  Eigen::Matrix<int64_t, 3, 1> cur_;
  int step_[3];
  float t_delta_[3], t_max_[3];
};

// Casts one bundle's ray through the allocated blocks (the layer is only read) and appends the
// updates it makes, in ray order.
class RayCaster {
 public:
  RayCaster(const DepthFrame& frame, TsdfLayer& layer, const TsdfOptions& o)
      : frame_(frame), layer_(layer), g_(layer.geometry()), o_(o),
        origin_(frame.T_world_cam.translation().cast<float>()),
        has_confidence_(!frame.confidence.empty()),
        has_normals_(o.distance == DistanceModel::kPlane) {
    const Transform T_cam_world = frame.T_world_cam.inverse();
    R_cw_ = T_cam_world.rotation().cast<float>();
    t_cw_ = T_cam_world.translation().cast<float>();
    fx_ = static_cast<float>(frame.camera.fx), fy_ = static_cast<float>(frame.camera.fy);
    cx_ = static_cast<float>(frame.camera.cx), cy_ = static_cast<float>(frame.camera.cy);
  }

  void Cast(const Bundle& b, std::vector<VoxelUpdate>& out) const {
    const float mu = g_.voxel_size(), tau = o_.TruncationDistance();
    const Eigen::Vector3f q =
        (b.point_weight_sum > 0 ? b.weighted_point_sum / b.point_weight_sum : b.point_sum / b.count).cast<float>();
    const float depth = static_cast<float>(b.depth_sum / b.count);
    const float c_point = static_cast<float>(b.confidence_sum / b.count);
    const float intensity = static_cast<float>(b.intensity_sum / b.count);
    const Eigen::Vector3f normal =
        b.normal_sum.squaredNorm() > 0 ? Eigen::Vector3f(b.normal_sum.normalized().cast<float>()) : Eigen::Vector3f::Zero();
    const Eigen::Vector3f to_point = q - origin_;
    const float range = to_point.norm();
    const Eigen::Vector3f dir = to_point / range;
    const Eigen::Vector3f start = o_.carving ? origin_ : Eigen::Vector3f(q - tau * dir);
    const Eigen::Vector3f end = q + tau * dir;
    // Only a voxel held as inside changes more than τ in front of q, so on the ray's free part (a
    // voxel's centre lies within half a diagonal of where the ray crosses it) blocks that hold
    // no inside voxel, or are not allocated, are crossed in one jump.
    const float length = (end - start).norm();
    const float s_start = (start - origin_).norm();
    const float free_until = range - tau - 0.87f * mu;
    const int n = g_.voxels_per_side();
    TsdfBlock* block = nullptr;
    BlockIndex block_index{INT32_MIN, 0, 0};
    VoxelWalk walk(start / mu, end / mu);
    for (;;) {
      const GlobalVoxelIndex gv{walk.voxel()[0], walk.voxel()[1], walk.voxel()[2]};
      const BlockIndex bidx = g_.BlockOf(gv);
      if (bidx != block_index) {
        block_index = bidx;
        block = layer_.Find(bidx);
      }
      if (!block || !block->summary.holds_inside) {
        const Eigen::Matrix<int64_t, 3, 1> lo(int64_t{bidx.x} * n, int64_t{bidx.y} * n, int64_t{bidx.z} * n);
        int axis;
        const float t_exit = walk.ExitOf(lo, n, axis);
        if (t_exit < 1.0f && s_start + t_exit * length <= free_until) {
          walk.JumpOut(lo, n, axis, t_exit);
          continue;
        }
      }
      if (block) Visit(b, q, dir, range, normal, depth, c_point, intensity, *block, gv, out);
      if (!walk.Next()) break;
    }
  }

 private:
  // The update of one voxel on the bundle's ray, if any.
  void Visit(const Bundle& b, const Eigen::Vector3f& q, const Eigen::Vector3f& dir, float range, const Eigen::Vector3f& normal,
             float depth, float c_point, float intensity, TsdfBlock& block, const GlobalVoxelIndex& gv,
             std::vector<VoxelUpdate>& out) const {
    const float mu = g_.voxel_size(), tau = o_.TruncationDistance();
    const Eigen::Vector3f center = g_.VoxelCenter(gv);
    const float along = range - (center - origin_).dot(dir);
    const int linear = g_.LinearIndex(g_.LocalOf(gv));
    float sdf = tau;
    bool keep = along > -tau;
    if (along > tau) {
      // Free space in front of the band: only a voxel held as inside learns anything.
      const TsdfVoxel& voxel = block.voxel(linear);
      keep = voxel.weight > 0.0f && voxel.distance < 0.0f;
    } else {
      sdf = StoredDistance(center, q, along, has_normals_ ? normal.data() : nullptr, tau);
    }
    if (!keep) return;
    // The bundle's points share the voxel, so its weight is their count times the weight at
    // their mean depth and confidence: the sum of their weights.
    const WeightInputs in{sdf, tau, mu, depth, VoxelConfidence(center, c_point), c_point};
    const float w = static_cast<float>(b.count) * ComputeWeight(o_.weighting, in);
    if (w > 0.0f) out.push_back({&block, linear, sdf, w, ConfidenceWeight(in), intensity, b.count});
  }

  // C₁: confidence of the pixel the voxel centre projects to (C₂ if it leaves the image).
  float VoxelConfidence(const Eigen::Vector3f& center, float c_point) const {
    if (!has_confidence_) return c_point;
    const PinholeCamera& cam = frame_.camera;
    const Eigen::Vector3f pc = R_cw_ * center + t_cw_;
    if (!(pc.z() > 1e-3f)) return c_point;
    const float inv_z = 1.0f / pc.z();
    const float uf = fx_ * pc.x() * inv_z + cx_ + 0.5f, vf = fy_ * pc.y() * inv_z + cy_ + 0.5f;
    if (!(uf >= 0.0f && vf >= 0.0f && uf < cam.width && vf < cam.height)) return c_point;
    const int u = static_cast<int>(uf), v = static_cast<int>(vf);
    const float c = frame_.confidence.ptr<float>(v)[u];
    return c >= 0.0f ? c : c_point;
  }

  const DepthFrame& frame_;
  TsdfLayer& layer_;
  const GridGeometry& g_;
  const TsdfOptions& o_;
  Eigen::Vector3f origin_;
  Eigen::Matrix3f R_cw_;
  Eigen::Vector3f t_cw_;
  float fx_, fy_, cx_, cy_;
  bool has_confidence_, has_normals_;
};

// Groups the updates by block (stable: ray order kept inside a block), sums each voxel's rays into
// one observation in that order and fuses it once. Returns the number of blocks changed.
std::size_t ApplyUpdates(const std::vector<std::vector<VoxelUpdate>>& gathered, const GridGeometry& g, const TsdfOptions& o,
                         bool has_intensity) {
  std::unordered_map<TsdfBlock*, std::vector<const VoxelUpdate*>> per_block;
  for (const auto& list : gathered)
    for (const auto& update : list) per_block[update.block].push_back(&update);
  std::vector<decltype(per_block)::value_type*> work;
  work.reserve(per_block.size());
  for (auto& entry : per_block) work.push_back(&entry);
  ParallelFor(work.size(), o.threads, [&](std::size_t wi) {
    auto& [block, updates] = *work[wi];
    thread_local std::vector<VoxelObservation> sums;  // all empty between blocks
    thread_local std::vector<int> touched;
    if (sums.size() < static_cast<std::size_t>(g.voxels_per_block())) sums.resize(g.voxels_per_block());
    touched.clear();
    for (const VoxelUpdate* u : updates) {
      VoxelObservation& sum = sums[u->linear];
      if (sum.points == 0) touched.push_back(u->linear);
      sum.Add(u->sdf, u->weight, u->confidence_weight, u->intensity, u->points);
    }
    for (int linear : touched) {
      TsdfVoxel& voxel = block->voxel(linear);
      if (voxel.free_space) voxel = TsdfVoxel{};
      FuseObservation(voxel, o.weight_update, o.max_weight, sums[linear], has_intensity);
      sums[linear] = VoxelObservation{};
    }
    FinishBlockUpdate(*block);
  });
  return per_block.size();
}

}  // namespace

IntegrationStats RaycastIntegrator::Integrate(const DepthFrame& frame, TsdfLayer& layer) const {
  frame.Validate();
  const GridGeometry& g = layer.geometry();
  const TsdfOptions& o = options_;
  IntegrationStats stats;
  const std::vector<Bundle> bundles = BundlePoints(frame, g, o);
  // The same near-surface (and free-space) blocks as the projective integrator.
  TouchedBlocks touched = AllocateTouchedBlocks(frame, layer, o);
  stats.blocks_allocated = touched.allocated;

  // One ray per bundle, in parallel chunks; updates are gathered in bundle order.
  const RayCaster caster(frame, layer, o);
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (bundles.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<VoxelUpdate>> gathered(chunks);
  ParallelFor(chunks, o.threads, [&](std::size_t ci) {
    for (std::size_t bi = ci * kChunk; bi < std::min(bundles.size(), (ci + 1) * kChunk); ++bi) caster.Cast(bundles[bi], gathered[ci]);
  });
  stats.blocks_updated = ApplyUpdates(gathered, g, o, !frame.intensity.empty());
  for (const auto& list : gathered) stats.voxels_updated += list.size();

  // Free space: a ray per surface bundle leaves voxels between rays untouched and crosses those
  // near the camera hundreds of times, so never-observed voxels are marked by projection instead.
  if (o.allocate_free_space) {
    std::vector<TsdfBlock*> seen = std::move(touched.near_surface);
    seen.insert(seen.end(), touched.free_space.begin(), touched.free_space.end());
    stats.voxels_updated += MarkFreeSpace(frame, seen, g, o);
  }
  return stats;
}

}  // namespace confmap::internal
