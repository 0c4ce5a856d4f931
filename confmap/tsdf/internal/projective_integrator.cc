#include "confmap/tsdf/internal/projective_integrator.h"

#include <atomic>
#include <cmath>

#include "confmap/core/parallel.h"
#include "confmap/tsdf/internal/frame_geometry.h"
#include "confmap/tsdf/internal/local_depth.h"
#include "confmap/tsdf/internal/surface_normal.h"

namespace confmap::internal {
namespace {

// Whether a block's bounding sphere can reach the frustum between the camera and max_depth.
bool BlockMayBeVisible(const Eigen::Vector3f& center_cam, float radius, const PinholeCamera& cam, float max_depth) {
  const float z = center_cam.z();
  if (z + radius <= 0.0f || z - radius > max_depth) return false;
  if (z <= radius) return true;  // straddles the image plane: keep it, the voxel loop decides
  const float u = static_cast<float>(cam.fx) * center_cam.x() / z + static_cast<float>(cam.cx);
  const float v = static_cast<float>(cam.fy) * center_cam.y() / z + static_cast<float>(cam.cy);
  // Radius in pixels, grown for the perspective of a sphere seen off-axis.
  const float r_px = static_cast<float>(std::max(cam.fx, cam.fy)) * radius / (z - radius) * 1.5f;
  return u > -r_px && v > -r_px && u < cam.width + r_px && v < cam.height + r_px;
}

struct Candidate {
  TsdfBlock* block;
  bool near_surface;  // else only its inside voxels (carving) and never-observed voxels (free space) can change
  bool free_space;    // crossed by viewing rays in front of the band (allocate_free_space)
};

// The blocks near the surface, in free space, and (with carving) the other allocated blocks in the
// view that hold inside voxels, in that order.
std::vector<Candidate> SelectBlocks(const DepthFrame& frame, TsdfLayer& layer, const TsdfOptions& o, IntegrationStats& stats) {
  const TouchedBlocks touched = AllocateTouchedBlocks(frame, layer, o);
  stats.blocks_allocated = touched.allocated;
  std::vector<Candidate> blocks;
  for (TsdfBlock* block : touched.near_surface) blocks.push_back({block, true, false});
  for (TsdfBlock* block : touched.free_space) blocks.push_back({block, false, true});
  if (!o.carving) return blocks;
  const GridGeometry& g = layer.geometry();
  const Transform T_cam_world = frame.T_world_cam.inverse();
  const Eigen::Matrix3f R = T_cam_world.rotation().cast<float>();
  const Eigen::Vector3f t = T_cam_world.translation().cast<float>();
  const float half = 0.5f * g.block_size();
  const float radius = half * std::sqrt(3.0f);
  auto listed = [](const std::vector<BlockIndex>& sorted, const BlockIndex& index) {
    return std::binary_search(sorted.begin(), sorted.end(), index);
  };
  // Each block is updated on its own, so the order they are listed in changes nothing.
  layer.ForEachBlockUnordered([&](TsdfBlock& block) {
    if (!block.summary.holds_inside) return;
    const Eigen::Vector3f center = g.BlockOrigin(block.index()) + Eigen::Vector3f::Constant(half);
    if (!BlockMayBeVisible(R * center + t, radius, frame.camera, o.max_depth + o.TruncationDistance())) return;
    if (listed(touched.near_indices, block.index()) || listed(touched.free_indices, block.index())) return;
    blocks.push_back({&block, false, false});
  });
  return blocks;
}

// One frame's update of one projected voxel.
class VoxelUpdater {
 public:
  VoxelUpdater(const DepthFrame& frame, const GridGeometry& g, const TsdfOptions& o, const VoxelProjector& projector)
      : frame_(frame),
        o_(o),
        projector_(projector),
        normals_(frame.depth, frame.camera, o.min_depth, o.max_depth),
        local_depth_(frame.depth, o.depth_window, o.min_depth, o.max_depth),
        mu_(g.voxel_size()),
        tau_(o.TruncationDistance()),
        half_footprint_px_(0.5f * g.voxel_size() * static_cast<float>(std::max(frame.camera.fx, frame.camera.fy))),
        plane_model_(o.distance == DistanceModel::kPlane),
        has_confidence_(!frame.confidence.empty()),
        has_intensity_(!frame.intensity.empty()) {}

  // Whether the voxel changed: fused with the pixel's measurement inside the band, carved or
  // marked free in front of it.
  bool Update(TsdfVoxel& voxel, const Eigen::Vector3f& p, float inv_z, int u, int v, float depth) const {
    const float tau = tau_;
    // ρ along the ray through the voxel is the depth difference times ‖p‖/z ≥ 1, so the depth
    // difference alone settles the voxels behind the band and in front of it without a root.
    float dz = depth - p.z();
    if (dz <= -tau) {
      // Hidden behind a nearer surface; the one beside that surface's silhouette may still reach it.
      if (!SurfaceInFootprint(voxel, p, inv_z, u, v, depth)) return false;
      dz = depth - p.z();
    }
    float along = dz;     // a lower bound of ρ in front of the surface
    float ray_scale = 1;  // ‖p‖/z, computed once the voxel may lie in the band
    if (dz <= tau) {
      ray_scale = p.norm() * inv_z;
      along = dz * ray_scale;
      if (along <= -tau) return false;
    }
    float sdf = tau;
    bool free_mark = false;
    if (along > tau) {
      // Free space in front of the band: only a voxel held as inside learns anything, and with
      // allocate_free_space one never observed.
      const bool carve = o_.carving && voxel.weight > 0.0f && voxel.distance < 0.0f;
      bool mark_free = o_.allocate_free_space && voxel.weight <= 0.0f;
      if (mark_free && o_.free_space_distance > 0.0f) mark_free = dz * p.norm() * inv_z <= o_.free_space_distance;
      if (carve || mark_free) {
        free_mark = !carve;
      } else {
        if (!SurfaceInFootprint(voxel, p, inv_z, u, v, depth)) return false;
        ray_scale = p.norm() * inv_z;
        along = (depth - p.z()) * ray_scale;
        if (!(along <= tau)) return false;
      }
    }
    if (!(along > tau) && !BandDistance(p, inv_z, u, v, ray_scale, depth, sdf)) return false;
    const float c = has_confidence_ ? frame_.confidence.ptr<float>(v)[u] : 1.0f;
    if (!(c >= 0.0f)) return false;  // NaN: the pixel has no confidence
    const WeightInputs in{sdf, tau, mu_, depth, c, c};
    const float w = free_mark ? o_.free_space_weight : ComputeWeight(o_.weighting, in);  // > 0 either way
    if (w <= 0.0f) return false;
    if (free_mark) {
      MarkFree(voxel, o_);
      return true;
    }
    const float intensity = has_intensity_ ? frame_.intensity.ptr<uint8_t>(v)[u] : voxel.intensity;
    if (voxel.free_space) voxel = TsdfVoxel{};
    FuseVoxel(voxel, o_.weight_update, o_.max_weight, sdf, w, ConfidenceWeight(in), intensity);
    return true;
  }

 private:
  // A never-observed voxel whose centre sees past a silhouette, or lies hidden behind one, may
  // still be cut by the rays of a surface beside it: the merged integrator's rays cross it there.
  // Looks at 16 pixels of its footprint, on the rings at one and 1.5 half-widths of the voxel (its
  // cube's outline reaches √3 half-widths), for the depth nearest the voxel's within one voxel;
  // on success (u, v, depth) become that pixel's. The tiles around the pixel rule out most voxels
  // at once, which is why a ring stays within one tile.
  bool SurfaceInFootprint(const TsdfVoxel& voxel, const Eigen::Vector3f& p, float inv_z, int& u, int& v, float& depth) const {
    if (!o_.footprint_search || voxel.weight > 0.0f) return false;
    const float r = half_footprint_px_ * inv_z;
    if (r < 0.5f) return false;
    const DepthTiles& tiles = projector_.tiles();
    float lo, hi;
    tiles.NeighbourhoodBounds(tiles.TileOf(u, v), lo, hi);
    if (!(lo - p.z() <= mu_ && hi - p.z() >= -mu_)) return false;
    static constexpr int kDirections[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
    const int w = frame_.depth.cols, h = frame_.depth.rows;
    float best = mu_, best_z = 0;
    int best_u = -1, best_v = -1;
    for (float ring : {1.0f, 1.5f}) {
      const int step = std::min(DepthTiles::kTile, std::max(1, static_cast<int>(ring * r + 0.5f)));
      for (const auto& d : kDirections) {
        const int x = u + d[0] * step, y = v + d[1] * step;
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        const float z = frame_.depth.ptr<float>(y)[x];
        if (!(z >= o_.min_depth && z <= o_.max_depth)) continue;
        const float gap = std::abs(z - p.z());
        if (gap < best) best = gap, best_z = z, best_u = x, best_v = y;
      }
    }
    if (best_u < 0) return false;
    // The surface the voxel would fuse there, its window's mean, must be as near: a lone noisy
    // pixel that happens to lie near the voxel is no surface.
    int pairs;
    const float mean = local_depth_.At(best_u, best_v, best_z, &pairs);
    if (!(std::abs(mean - p.z()) < mu_) || (o_.depth_window > 0 && pairs < 1)) return false;
    u = best_u, v = best_v, depth = best_z;
    return true;
  }

  // Inside the band the voxel fuses the mean depth of its pixel's surface patch (`depth` becomes
  // it) at the stored distance `sdf`; false where that mean leaves the band, or the silhouette
  // guard holds the voxel back.
  bool BandDistance(const Eigen::Vector3f& p, float inv_z, int u, int v, float ray_scale, float& depth, float& sdf) const {
    depth = local_depth_.At(u, v, depth);
    const float along = (depth - p.z()) * ray_scale;
    if (along <= -tau_ || along > tau_) return false;
    if (along < -mu_ && SeesPastInFootprint(inv_z, u, v, depth)) return false;
    sdf = along;
    float normal[3];
    if (plane_model_ && normals_.At(u, v, normal)) {
      const float fx = projector_.fx(), fy = projector_.fy(), cx = projector_.cx(), cy = projector_.cy();
      const Eigen::Vector3f q(depth * (u - cx) / fx, depth * (v - cy) / fy, depth);
      sdf = StoredDistance(p, q, along, normal, tau_);
    }
    return true;
  }

  // A voxel more than a voxel behind the surface (at `depth`) whose cube's outline also sees past
  // it straddles a silhouette: it may lie beside the object, not in it (the space above a wall's
  // top edge seen from below). Looks at the 8 pixels one half-width away for no return or a depth
  // two bands beyond, a step that depth noise seldom makes: a guard that fired on noise would drop
  // the negative tail of a voxel's observations and bias its mean outwards (one band did, by 5 mm
  // on a plane under disparity noise).
  bool SeesPastInFootprint(float inv_z, int u, int v, float depth) const {
    if (!o_.silhouette_guard) return false;
    const float limit = depth + 2.0f * tau_;
    const int r = std::max(1, static_cast<int>(half_footprint_px_ * inv_z + 0.5f));
    // Within a tile of the pixel the tiles' farthest view rules out most voxels at once.
    if (r <= DepthTiles::kTile && projector_.tiles().NeighbourhoodFarthest(projector_.tiles().TileOf(u, v)) <= limit)
      return false;
    static constexpr int kDirections[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
    const int w = frame_.depth.cols, h = frame_.depth.rows;
    for (const auto& d : kDirections) {
      const int x = u + d[0] * r, y = v + d[1] * r;
      if (x < 0 || y < 0 || x >= w || y >= h) continue;
      const float z = frame_.depth.ptr<float>(y)[x];
      if (!(z >= o_.min_depth && z <= o_.max_depth) || z > limit) return true;
    }
    return false;
  }

  const DepthFrame& frame_;
  const TsdfOptions& o_;
  const VoxelProjector& projector_;
  const DepthNormals normals_;
  const LocalDepth local_depth_;
  const float mu_, tau_;           // voxel size μ and truncation τ, metres
  const float half_footprint_px_;  // half a voxel's width in pixels at 1 m
  const bool plane_model_, has_confidence_, has_intensity_;
};

}  // namespace

IntegrationStats ProjectiveIntegrator::Integrate(const DepthFrame& frame, TsdfLayer& layer) const {
  frame.Validate();
  const TsdfOptions& o = options_;
  IntegrationStats stats;
  const std::vector<Candidate> blocks = SelectBlocks(frame, layer, o, stats);
  const VoxelProjector projector(frame, layer.geometry(), o);
  const VoxelUpdater updater(frame, layer.geometry(), o, projector);
  std::atomic<std::size_t> voxels_updated{0}, blocks_updated{0};
  ParallelFor(blocks.size(), o.threads, [&](std::size_t bi) {
    const Candidate& candidate = blocks[bi];
    // Away from the surface only inside voxels (carving) and never-observed ones (free space) can change.
    auto skip = [&](const TsdfVoxel& voxel) {
      return !candidate.near_surface && !(voxel.weight > 0.0f && voxel.distance < 0.0f) &&
             !(candidate.free_space && voxel.weight <= 0.0f);
    };
    std::size_t updated = 0;
    bool gained_inside = false;
    // In front of the band only carving and free-space marks change a voxel.
    const bool in_front_matters = (o.carving && candidate.block->summary.holds_inside) || o.allocate_free_space;
    projector.ForEachProjectedVoxel(*candidate.block, in_front_matters, skip,
                                    [&](TsdfVoxel& voxel, const Eigen::Vector3f& p, float inv_z, int u, int v, float depth) {
                                      if (!updater.Update(voxel, p, inv_z, u, v, depth)) return;
                                      ++updated;
                                      gained_inside |= voxel.weight > 0.0f && voxel.distance < 0.0f;
                                    });
    if (updated > 0) {
      FinishBlockUpdate(*candidate.block, gained_inside);
      voxels_updated += updated;
      ++blocks_updated;
    }
  });
  stats.voxels_updated = voxels_updated;
  stats.blocks_updated = blocks_updated;
  return stats;
}

}  // namespace confmap::internal
