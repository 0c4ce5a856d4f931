#include "confmap/tsdf/raycast_integrator.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "confmap/core/parallel.h"
#include "confmap/tsdf/surface_normal.h"

namespace confmap {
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
  TsdfLayer::BlockType* block;
  int linear;
  float sdf, weight, confidence_weight, intensity;
  int points;
};

}  // namespace

IntegrationStats RaycastIntegrator::Integrate(const DepthFrame& frame, TsdfLayer& layer) const {
  frame.Validate();
  const GridGeometry& g = layer.geometry();
  const TsdfOptions& o = options_;
  const PinholeCamera& cam = frame.camera;
  IntegrationStats stats;

  // 1. Bundle points per voxel, in pixel order.
  std::vector<Bundle> bundles;
  std::unordered_map<GlobalVoxelIndex, std::size_t, GlobalVoxelIndexHash> bundle_of;
  bundle_of.reserve(static_cast<std::size_t>(cam.width) * cam.height / 8);
  const bool has_confidence = !frame.confidence.empty(), has_intensity = !frame.intensity.empty();
  const bool has_normals = o.distance == DistanceModel::kPlane;
  const DepthNormals normals(frame.depth, frame.camera, o.min_depth, o.max_depth);
  const Eigen::Matrix3d R_wc = frame.T_world_cam.rotation();
  for (int v = 0; v < cam.height; ++v) {
    const float* depth_row = frame.depth.ptr<float>(v);
    for (int u = 0; u < cam.width; ++u) {
      const float z = depth_row[u];
      if (!(z >= o.min_depth && z <= o.max_depth)) continue;
      const float c = has_confidence ? frame.confidence.ptr<float>(v)[u] : 1.0f;
      if (!(c >= 0.0f)) continue;
      const Eigen::Vector3d q = frame.T_world_cam * cam.Backproject(u, v, z);
      auto [it, inserted] = bundle_of.try_emplace(g.VoxelOf(q.cast<float>()), bundles.size());
      if (inserted) bundles.emplace_back();
      Bundle& b = bundles[it->second];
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

  // 2. Allocate the same near-surface (and free-space) blocks as the projective integrator.
  std::vector<TsdfLayer::BlockType*> seen;
  const std::vector<BlockIndex> near = BlocksNearSurface(frame, g, o);
  for (const BlockIndex& index : near) {
    if (!layer.Find(index)) ++stats.blocks_allocated;
    seen.push_back(&layer.Allocate(index));
  }
  if (o.allocate_free_space) {
    for (const BlockIndex& index : BlocksInFreeSpace(frame, g, o)) {
      if (std::binary_search(near.begin(), near.end(), index)) continue;
      if (!layer.Find(index)) ++stats.blocks_allocated;
      seen.push_back(&layer.Allocate(index));
    }
  }

  // 3. Cast one ray per bundle (parallel, layer read-only), gathering updates in bundle order.
  const Eigen::Vector3f origin = frame.T_world_cam.translation().cast<float>();
  const Transform T_cam_world = frame.T_world_cam.inverse();
  const Eigen::Matrix3f R_cw = T_cam_world.rotation().cast<float>();
  const Eigen::Vector3f t_cw = T_cam_world.translation().cast<float>();
  const float mu = g.voxel_size(), tau = o.truncation;
  const std::size_t chunk = 256;
  const std::size_t chunks = (bundles.size() + chunk - 1) / chunk;
  std::vector<std::vector<VoxelUpdate>> gathered(chunks);
  ParallelFor(chunks, o.threads, [&](std::size_t ci) {
    auto& out = gathered[ci];
    for (std::size_t bi = ci * chunk; bi < std::min(bundles.size(), (ci + 1) * chunk); ++bi) {
      const Bundle& b = bundles[bi];
      const Eigen::Vector3f q =
          (b.point_weight_sum > 0 ? b.weighted_point_sum / b.point_weight_sum : b.point_sum / b.count).cast<float>();
      const float depth = static_cast<float>(b.depth_sum / b.count);
      const float c_point = static_cast<float>(b.confidence_sum / b.count);
      const float intensity = static_cast<float>(b.intensity_sum / b.count);
      const Eigen::Vector3f normal =
          b.normal_sum.squaredNorm() > 0 ? Eigen::Vector3f(b.normal_sum.normalized().cast<float>()) : Eigen::Vector3f::Zero();
      const Eigen::Vector3f to_point = q - origin;
      const float range = to_point.norm();
      const Eigen::Vector3f dir = to_point / range;
      const Eigen::Vector3f start = o.carving ? origin : Eigen::Vector3f(q - tau * dir);
      const Eigen::Vector3f end = q + tau * dir;
      // Amanatides–Woo traversal of the voxels the segment crosses, in voxel units.
      const Eigen::Vector3f s = start / mu, e = end / mu;
      const Eigen::Vector3f d = e - s;
      Eigen::Vector3i cur = s.array().floor().cast<int>();
      const Eigen::Vector3i last = e.array().floor().cast<int>();
      Eigen::Vector3i step;
      Eigen::Vector3f t_max, t_delta;
      for (int k = 0; k < 3; ++k) {
        step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
        t_delta[k] = step[k] != 0 ? std::abs(1.0f / d[k]) : INFINITY;
        const float boundary = step[k] > 0 ? cur[k] + 1.0f : static_cast<float>(cur[k]);
        t_max[k] = step[k] != 0 ? (boundary - s[k]) / d[k] : INFINITY;
      }
      TsdfLayer::BlockType* block = nullptr;
      BlockIndex block_index{INT32_MIN, 0, 0};
      const int max_steps = std::abs(last.x() - cur.x()) + std::abs(last.y() - cur.y()) + std::abs(last.z() - cur.z()) + 1;
      for (int stepped = 0; stepped < max_steps; ++stepped) {
        const GlobalVoxelIndex gv{cur.x(), cur.y(), cur.z()};
        const BlockIndex bidx = g.BlockOf(gv);
        if (bidx != block_index) {
          block_index = bidx;
          block = const_cast<TsdfLayer&>(layer).Find(bidx);
        }
        if (block) {
          const Eigen::Vector3f center = g.VoxelCenter(gv);
          const float along = range - (center - origin).dot(dir);
          const int linear = g.LinearIndex(g.LocalOf(gv));
          float sdf = tau;
          bool keep = along > -tau;
          if (along > tau) {
            // Free space in front of the band: only a voxel held as inside learns anything.
            const TsdfVoxel& voxel = block->voxel(linear);
            keep = voxel.weight > 0.0f && voxel.distance < 0.0f;
          } else {
            sdf = StoredDistance(center, q, along, has_normals ? normal.data() : nullptr, tau);
          }
          if (keep) {
            // C₁: confidence of the pixel the voxel centre projects to (C₂ if it leaves the image).
            float c_voxel = c_point;
            if (has_confidence) {
              const Eigen::Vector3f pc = R_cw * center + t_cw;
              if (pc.z() > 1e-3f) {
                const int u = static_cast<int>(std::floor(cam.fx * pc.x() / pc.z() + cam.cx + 0.5));
                const int v = static_cast<int>(std::floor(cam.fy * pc.y() / pc.z() + cam.cy + 0.5));
                if (u >= 0 && v >= 0 && u < cam.width && v < cam.height) {
                  const float c = frame.confidence.ptr<float>(v)[u];
                  if (c >= 0.0f) c_voxel = c;
                }
              }
            }
            // The bundle's points share the voxel, so its weight is their count times the weight at
            // their mean depth and confidence: the sum of their weights.
            const WeightInputs in{sdf, tau, mu, depth, c_voxel, c_point};
            const float w = static_cast<float>(b.count) * ComputeWeight(o.weighting, in);
            if (w > 0.0f) out.push_back({block, linear, sdf, w, ConfidenceWeight(in), intensity, b.count});
          }
        }
        const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
        if (t_max[axis] > 1.0f) break;
        cur[axis] += step[axis];
        t_max[axis] += t_delta[axis];
      }
    }
  });

  // 4. Group by block (stable: bundle order kept inside a block), sum each voxel's rays into one
  // observation in that order and fuse it once.
  std::unordered_map<TsdfLayer::BlockType*, std::vector<const VoxelUpdate*>> per_block;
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
      if (IsFreeSpaceMark(voxel)) voxel = TsdfVoxel{};
      FuseObservation(voxel, o.weight_update, o.max_weight, sums[linear], has_intensity);
      sums[linear] = VoxelObservation{};
    }
    block->updated = true;
    block->holds_inside = false;
    for (const TsdfVoxel& v : *block)
      if (v.weight > 0.0f && v.distance < 0.0f) {
        block->holds_inside = true;
        break;
      }
  });
  stats.blocks_updated = per_block.size();
  for (const auto& list : gathered) stats.voxels_updated += list.size();
  // 5. Free space: a ray per surface bundle leaves voxels between rays untouched and crosses those
  // near the camera hundreds of times, so never-observed voxels are marked by projection instead.
  if (o.allocate_free_space) stats.voxels_updated += MarkFreeSpace(frame, seen, g, o);
  return stats;
}

}  // namespace confmap
