#include "confmap/tsdf/internal/raycast_integrator.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "confmap/core/parallel.h"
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

// The frame's valid points bundled per voxel, in pixel order of each bundle's first point.
std::vector<Bundle> BundlePoints(const DepthFrame& frame, const GridGeometry& g, const TsdfOptions& o) {
  const PinholeCamera& cam = frame.camera;
  std::vector<Bundle> bundles;
  std::unordered_map<GlobalVoxelIndex, std::size_t, GlobalVoxelIndexHash> bundle_of;
  bundle_of.reserve(static_cast<std::size_t>(cam.width) * cam.height / 8);
  const bool has_confidence = !frame.confidence.empty(), has_intensity = !frame.intensity.empty();
  const bool has_normals = o.distance == DistanceModel::kPlane;
  const DepthNormals normals(frame.depth, frame.camera, o.min_depth, o.max_depth);
  const Eigen::Matrix3d R_wc = frame.T_world_cam.rotation();
  // Neighbouring pixels mostly land in the same voxel (a 5 cm voxel spans 8 pixels at 2.25 m and
  // f = 360 px), so the previous pixel's bundle is tried before the hash map.
  GlobalVoxelIndex last_voxel{INT32_MIN, 0, 0};
  std::size_t last_bundle = 0;
  for (int v = 0; v < cam.height; ++v) {
    const float* depth_row = frame.depth.ptr<float>(v);
    for (int u = 0; u < cam.width; ++u) {
      const float z = depth_row[u];
      if (!(z >= o.min_depth && z <= o.max_depth)) continue;
      const float c = has_confidence ? frame.confidence.ptr<float>(v)[u] : 1.0f;
      if (!(c >= 0.0f)) continue;
      const Eigen::Vector3d q = frame.T_world_cam * cam.Backproject(u, v, z);
      const GlobalVoxelIndex voxel = g.VoxelOf(q.cast<float>());
      if (!(voxel == last_voxel)) {
        auto [it, inserted] = bundle_of.try_emplace(voxel, bundles.size());
        if (inserted) bundles.emplace_back();
        last_voxel = voxel;
        last_bundle = it->second;
      }
      Bundle& b = bundles[last_bundle];
      // A point's own weight: the weighting at the surface, where the voxel's pixel is the point's.
      const double point_weight = ComputeWeight(o.weighting, WeightInputs{0.0f, o.truncation, g.voxel_size(), z, c, c});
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

// Calls visit(voxel) for each voxel the segment from `start` to `end` (voxel units) crosses, in
// order (Amanatides–Woo).
template <class Visit>
void ForEachVoxelOnSegment(const Eigen::Vector3f& start, const Eigen::Vector3f& end, Visit&& visit) {
  const Eigen::Vector3f d = end - start;
  Eigen::Vector3i cur = start.array().floor().cast<int>();
  const Eigen::Vector3i last = end.array().floor().cast<int>();
  Eigen::Vector3i step;
  Eigen::Vector3f t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
    t_delta[k] = step[k] != 0 ? std::abs(1.0f / d[k]) : INFINITY;
    const float boundary = step[k] > 0 ? cur[k] + 1.0f : static_cast<float>(cur[k]);
    t_max[k] = step[k] != 0 ? (boundary - start[k]) / d[k] : INFINITY;
  }
  const int max_steps = std::abs(last.x() - cur.x()) + std::abs(last.y() - cur.y()) + std::abs(last.z() - cur.z()) + 1;
  for (int stepped = 0; stepped < max_steps; ++stepped) {
    visit(GlobalVoxelIndex{cur.x(), cur.y(), cur.z()});
    const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[axis] > 1.0f) break;
    cur[axis] += step[axis];
    t_max[axis] += t_delta[axis];
  }
}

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
  }

  void Cast(const Bundle& b, std::vector<VoxelUpdate>& out) const {
    const float mu = g_.voxel_size(), tau = o_.truncation;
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
    TsdfBlock* block = nullptr;
    BlockIndex block_index{INT32_MIN, 0, 0};
    ForEachVoxelOnSegment(start / mu, end / mu, [&](const GlobalVoxelIndex& gv) {
      const BlockIndex bidx = g_.BlockOf(gv);
      if (bidx != block_index) {
        block_index = bidx;
        block = layer_.Find(bidx);
      }
      if (!block) return;
      const Eigen::Vector3f center = g_.VoxelCenter(gv);
      const float along = range - (center - origin_).dot(dir);
      const int linear = g_.LinearIndex(g_.LocalOf(gv));
      float sdf = tau;
      bool keep = along > -tau;
      if (along > tau) {
        // Free space in front of the band: only a voxel held as inside learns anything.
        const TsdfVoxel& voxel = block->voxel(linear);
        keep = voxel.weight > 0.0f && voxel.distance < 0.0f;
      } else {
        sdf = StoredDistance(center, q, along, has_normals_ ? normal.data() : nullptr, tau);
      }
      if (!keep) return;
      // The bundle's points share the voxel, so its weight is their count times the weight at
      // their mean depth and confidence: the sum of their weights.
      const WeightInputs in{sdf, tau, mu, depth, VoxelConfidence(center, c_point), c_point};
      const float w = static_cast<float>(b.count) * ComputeWeight(o_.weighting, in);
      if (w > 0.0f) out.push_back({block, linear, sdf, w, ConfidenceWeight(in), intensity, b.count});
    });
  }

 private:
  // C₁: confidence of the pixel the voxel centre projects to (C₂ if it leaves the image).
  float VoxelConfidence(const Eigen::Vector3f& center, float c_point) const {
    if (!has_confidence_) return c_point;
    const PinholeCamera& cam = frame_.camera;
    const Eigen::Vector3f pc = R_cw_ * center + t_cw_;
    if (!(pc.z() > 1e-3f)) return c_point;
    const int u = static_cast<int>(std::floor(cam.fx * pc.x() / pc.z() + cam.cx + 0.5));
    const int v = static_cast<int>(std::floor(cam.fy * pc.y() / pc.z() + cam.cy + 0.5));
    if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return c_point;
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
