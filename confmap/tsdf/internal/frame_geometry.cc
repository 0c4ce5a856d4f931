#include "confmap/tsdf/internal/frame_geometry.h"

#include <cmath>

#include "confmap/core/parallel.h"
#include "confmap/core/simd.h"
#include "confmap/tsdf/internal/block_set.h"

namespace confmap::internal {
namespace {

// Which blocks a frame touches is decided on a sparse grid of its rays, one every kRayStride
// pixels each way; the boxes around them are widened to cover the rays in between.
constexpr int kRayStride = 8;

// Calls visit(z, ray) for each sampled pixel with a depth z in [min_depth, max_depth]; ray is
// ((u − cx)/fx, (v − cy)/fy, 1), camera frame.
template <class Visit>
void ForEachSampledRay(const DepthFrame& frame, const TsdfOptions& options, Visit&& visit) {
  const PinholeCamera& cam = frame.camera;
  // The rays' x components, one per sampled column, divided once per frame.
  std::vector<float> ray_x;
  for (int u = kRayStride / 2; u < cam.width; u += kRayStride) ray_x.push_back(static_cast<float>((u - cam.cx) / cam.fx));
  for (int v = kRayStride / 2; v < cam.height; v += kRayStride) {
    const float* row = frame.depth.ptr<float>(v);
    const float ray_y = static_cast<float>((v - cam.cy) / cam.fy);
    for (int u = kRayStride / 2, i = 0; u < cam.width; u += kRayStride, ++i) {
      const float z = row[u];
      if (!(z >= options.min_depth && z <= options.max_depth)) continue;
      visit(z, Eigen::Vector3f(ray_x[i], ray_y, 1.0f));
    }
  }
}

// Inserts the blocks that boxes overlap into a BlockSet. Neighbouring rays mostly give the same
// blocks, so a box whose block range repeats the previous one's is not walked again.
class BoxInserter {
 public:
  BoxInserter(BlockSet& set, float block_size) : set_(set), inv_block_(1.0f / block_size) {}

  void Insert(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
    const Eigen::Vector3i b0 = (lo * inv_block_).array().floor().cast<int>();
    const Eigen::Vector3i b1 = (hi * inv_block_).array().floor().cast<int>();
    if (b0 == last0_ && b1 == last1_) return;
    last0_ = b0, last1_ = b1;
    for (int z = b0.z(); z <= b1.z(); ++z)
      for (int y = b0.y(); y <= b1.y(); ++y)
        for (int x = b0.x(); x <= b1.x(); ++x) set_.Insert({x, y, z});
  }

 private:
  BlockSet& set_;
  float inv_block_;
  Eigen::Vector3i last0_ = Eigen::Vector3i::Constant(1), last1_ = Eigen::Vector3i::Zero();  // an empty range
};

// Folds one depth row into the least and greatest valid depth of each column, and the farthest
// view (infinite where a pixel has no valid depth).
CONFMAP_ROW_KERNEL void ReduceColumns(const float* __restrict row, int width, float min_depth, float max_depth,
                                      float* __restrict column_lo, float* __restrict column_hi,
                                      float* __restrict column_far) {
  for (int u = 0; u < width; ++u) {
    const float d = row[u];
    const bool valid = (d >= min_depth) & (d <= max_depth);  // false for NaN; no branch, for the vector lanes
    const float lo = valid ? d : INFINITY, hi = valid ? d : -INFINITY, far = valid ? d : INFINITY;
    const float a = column_lo[u], b = column_hi[u], c = column_far[u];
    column_lo[u] = lo < a ? lo : a;
    column_hi[u] = hi > b ? hi : b;
    column_far[u] = far > c ? far : c;
  }
}

}  // namespace

std::vector<BlockIndex> BlocksNearSurface(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Each sample's band segment [q − τ, q + τ] is widened by half the gap to the neighbouring
  // sampled rays plus half a voxel diagonal, so no block the band crosses is missed.
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float fmin = static_cast<float>(std::min(frame.camera.fx, frame.camera.fy));
  const float margin_per_metre = 0.71f * kRayStride / fmin, margin_voxel = 0.87f * geometry.voxel_size();
  BlockSet set;
  BoxInserter boxes(set, geometry.block_size());
  ForEachSampledRay(frame, options, [&](float z, const Eigen::Vector3f& ray) {
    const Eigen::Vector3f ray_world = R * ray;
    const Eigen::Vector3f q = ray_world * z + t;
    const Eigen::Vector3f half_band = ray_world * (options.TruncationDistance() / ray.norm());  // τ along the ray
    const float margin = margin_per_metre * z + margin_voxel;
    const Eigen::Vector3f a = q - half_band, b = q + half_band;
    boxes.Insert(a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin);
  });
  return set.Sorted();
}

std::vector<BlockIndex> BlocksInFreeSpace(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options) {
  // Each ray from its start to q − τ is cut into pieces of half a block, and each piece's box is
  // widened by the gap to the next sampled ray at its far end plus one voxel.
  const Eigen::Matrix3f R = frame.T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f t = frame.T_world_cam.translation().cast<float>();
  const float fmin = static_cast<float>(std::min(frame.camera.fx, frame.camera.fy));
  const float piece = 0.5f * geometry.block_size();
  BlockSet set;
  BoxInserter boxes(set, geometry.block_size());
  ForEachSampledRay(frame, options, [&](float z, const Eigen::Vector3f& ray) {
    const float ray_norm = ray.norm();
    const Eigen::Vector3f dir = R * (ray / ray_norm);
    const float range = z * ray_norm;
    const float end = range - options.TruncationDistance();
    float s = options.free_space_distance > 0 ? std::max(0.0f, range - options.free_space_distance) : 0.0f;
    for (; s < end; s += piece) {
      const float e = std::min(s + piece, end);
      const Eigen::Vector3f a = t + s * dir, b = t + e * dir;
      const float margin = kRayStride * (e / ray_norm) / fmin + geometry.voxel_size();
      boxes.Insert(a.cwiseMin(b).array() - margin, a.cwiseMax(b).array() + margin);
    }
  });
  return set.Sorted();
}

TouchedBlocks AllocateTouchedBlocks(const DepthFrame& frame, TsdfLayer& layer, const TsdfOptions& options) {
  TouchedBlocks out;
  auto allocate = [&](const BlockIndex& index) {
    if (!layer.Find(index)) ++out.allocated;
    return &layer.Allocate(index);
  };
  out.near_indices = BlocksNearSurface(frame, layer.geometry(), options);
  for (const BlockIndex& index : out.near_indices) out.near_surface.push_back(allocate(index));
  if (options.allocate_free_space) {
    out.free_indices = BlocksInFreeSpace(frame, layer.geometry(), options);
    for (const BlockIndex& index : out.free_indices)
      if (!std::binary_search(out.near_indices.begin(), out.near_indices.end(), index))
        out.free_space.push_back(allocate(index));
  }
  return out;
}

DepthTiles::DepthTiles(const cv::Mat& depth, float min_depth, float max_depth)
    : tiles_x_((depth.cols + kTile - 1) / kTile) {
  const int tiles_y = (depth.rows + kTile - 1) / kTile;
  bounds_.resize(2 * static_cast<std::size_t>(tiles_x_) * tiles_y);
  // Each band of kTile rows is reduced down its columns first, on vector lanes, then along each
  // tile's kTile columns.
  std::vector<float> column_lo(depth.cols), column_hi(depth.cols), column_far(depth.cols);
  std::vector<float> far(bounds_.size() / 2);
  for (int ty = 0; ty < tiles_y; ++ty) {
    std::fill(column_lo.begin(), column_lo.end(), INFINITY);
    std::fill(column_hi.begin(), column_hi.end(), -INFINITY);
    std::fill(column_far.begin(), column_far.end(), -INFINITY);
    for (int v = ty * kTile; v < std::min(depth.rows, (ty + 1) * kTile); ++v)
      ReduceColumns(depth.ptr<float>(v), depth.cols, min_depth, max_depth, column_lo.data(), column_hi.data(),
                    column_far.data());
    float* bounds = &bounds_[2 * static_cast<std::size_t>(ty) * tiles_x_];
    for (int tx = 0; tx < tiles_x_; ++tx) {
      float a = INFINITY, b = -INFINITY, c = -INFINITY;
      for (int u = tx * kTile; u < std::min(depth.cols, (tx + 1) * kTile); ++u)
        a = std::min(a, column_lo[u]), b = std::max(b, column_hi[u]), c = std::max(c, column_far[u]);
      bounds[2 * tx] = a, bounds[2 * tx + 1] = b;
      far[static_cast<std::size_t>(ty) * tiles_x_ + tx] = c;
    }
  }
  near_.resize(bounds_.size());
  near_far_.resize(far.size());
  for (int ty = 0; ty < tiles_y; ++ty)
    for (int tx = 0; tx < tiles_x_; ++tx) {
      float a = INFINITY, b = -INFINITY, c = -INFINITY;
      for (int y = std::max(0, ty - 1); y <= std::min(tiles_y - 1, ty + 1); ++y)
        for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) {
          const std::size_t k = static_cast<std::size_t>(y) * tiles_x_ + x;
          a = std::min(a, bounds_[2 * k]), b = std::max(b, bounds_[2 * k + 1]), c = std::max(c, far[k]);
        }
      const std::size_t k = static_cast<std::size_t>(ty) * tiles_x_ + tx;
      near_[2 * k] = a, near_[2 * k + 1] = b, near_far_[k] = c;
    }
}

VoxelProjector::VoxelProjector(const DepthFrame& frame, const GridGeometry& geometry, const TsdfOptions& options)
    : geometry_(geometry), tiles_(frame.depth, options.min_depth, options.max_depth) {
  const Transform T_cam_world = frame.T_world_cam.inverse();
  R_ = T_cam_world.rotation().cast<float>();
  t_ = T_cam_world.translation().cast<float>();
  const PinholeCamera& cam = frame.camera;
  fx_ = static_cast<float>(cam.fx), fy_ = static_cast<float>(cam.fy);
  cx_ = static_cast<float>(cam.cx), cy_ = static_cast<float>(cam.cy);
  u_max_ = cam.width - 0.5f, v_max_ = cam.height - 0.5f;
  width_ = cam.width, height_ = cam.height;
  half_footprint_ = 0.5f * geometry.voxel_size() * std::max(fx_, fy_);
  min_depth_ = options.min_depth, max_depth_ = options.max_depth;
  truncation_ = options.TruncationDistance();
  depth_data_ = frame.depth.data;
  depth_step_ = frame.depth.step;
}

bool VoxelProjector::BrickMayMatter(const Eigen::Vector3f& first, const Eigen::Matrix3f& steps, const Eigen::Vector3i& extent,
                                    float front_limit) const {
  float z_lo = INFINITY, z_hi = -INFINITY, u_lo = INFINITY, u_hi = -INFINITY, v_lo = INFINITY, v_hi = -INFINITY;
  // Corner c is `first` plus the brick's edge along each axis whose bit c has.
  const Eigen::Vector3f edge_x = steps.col(0) * static_cast<float>(extent.x() - 1);
  const Eigen::Vector3f edge_y = steps.col(1) * static_cast<float>(extent.y() - 1);
  const Eigen::Vector3f edge_z = steps.col(2) * static_cast<float>(extent.z() - 1);
  Eigen::Vector3f corners[8];
  corners[0] = first, corners[1] = first + edge_x, corners[2] = first + edge_y, corners[3] = corners[1] + edge_y;
  for (int c = 0; c < 4; ++c) corners[c + 4] = corners[c] + edge_z;
  for (const Eigen::Vector3f& p : corners) z_lo = std::min(z_lo, p.z()), z_hi = std::max(z_hi, p.z());
  if (z_hi <= 1e-3f) return false;  // wholly behind the camera
  // Every depth a voxel of the brick could meet lies in [lo, hi] of the tiles under it.
  float lo = INFINITY, hi = -INFINITY;
  if (z_lo <= 1e-3f) {
    lo = min_depth_, hi = max_depth_;  // straddles the image plane: its projection is unbounded
  } else {
    // The centres' projections lie in the hull of the corners' projections.
    for (const Eigen::Vector3f& p : corners) {
      const float inv_z = 1.0f / p.z(), uf = fx_ * p.x() * inv_z + cx_, vf = fy_ * p.y() * inv_z + cy_;
      u_lo = std::min(u_lo, uf), u_hi = std::max(u_hi, uf), v_lo = std::min(v_lo, vf), v_hi = std::max(v_hi, vf);
    }
    const float reach = half_footprint_ / z_lo;
    if (u_hi < -0.5f - reach || v_hi < -0.5f - reach || u_lo >= u_max_ + reach || v_lo >= v_max_ + reach) return false;
    auto pixel = [](float f, int size) { return static_cast<int>(std::min(size - 1.0f, std::max(0.0f, f + 0.5f))); };
    const int tx0 = pixel(u_lo, width_) / DepthTiles::kTile, tx1 = pixel(u_hi, width_) / DepthTiles::kTile;
    const int ty0 = pixel(v_lo, height_) / DepthTiles::kTile, ty1 = pixel(v_hi, height_) / DepthTiles::kTile;
    // Wide footprints are read from the tiles' 3 × 3 neighbourhoods, every third tile.
    const bool wide = tx1 - tx0 > 2 || ty1 - ty0 > 2;
    const int stride = wide ? 3 : 1, first_x = wide ? std::min(tx0 + 1, tx1) : tx0, first_y = wide ? std::min(ty0 + 1, ty1) : ty0;
    for (int ty = first_y;; ty = std::min(ty + stride, ty1)) {
      for (int tx = first_x;; tx = std::min(tx + stride, tx1)) {
        float a, b;
        const int tile = ty * tiles_.tiles_x() + tx;
        if (wide) tiles_.NeighbourhoodBounds(tile, a, b);
        else tiles_.Bounds(tile, a, b);
        lo = std::min(lo, a), hi = std::max(hi, b);
        if (tx == tx1) break;
      }
      if (ty == ty1) break;
    }
  }
  return hi - z_lo > -truncation_ && lo - z_hi <= front_limit;
}

CONFMAP_ROW_KERNEL std::uint64_t VoxelProjector::ProjectBrick(const Eigen::Vector3f& first, const Eigen::Matrix3f& steps,
                                                              const Eigen::Vector3i& extent, float front_limit,
                                                              ProjectedBrick& out) const {
  if (!BrickMayMatter(first, steps, extent, front_limit)) return 0;
  constexpr int kSide = ProjectedBrick::kSide, kVoxels = ProjectedBrick::kVoxels;
  const float u_clamp = static_cast<float>(width_ - 1), v_clamp = static_cast<float>(height_ - 1);
  const float fx = fx_, fy = fy_, cx = cx_, cy = cy_, u_max = u_max_, v_max = v_max_, reach_1m = half_footprint_;
  const int tiles_x = tiles_.tiles_x(), ex = extent.x(), ey = extent.y(), ez = extent.z();
  float z_of[kVoxels];
  int tile_of[kVoxels];
  uint8_t in_image_of[kVoxels];
  // Branch-free over all voxels of a full brick, so that it runs on vector lanes.
  for (int i = 0; i < kVoxels; ++i) {
    const int x = i % kSide, y = i / kSide % kSide, z = i / (kSide * kSide);
    const float xf = static_cast<float>(x), yf = static_cast<float>(y), zf = static_cast<float>(z);
    const float px = first.x() + steps(0, 0) * xf + steps(0, 1) * yf + steps(0, 2) * zf;
    const float py = first.y() + steps(1, 0) * xf + steps(1, 1) * yf + steps(1, 2) * zf;
    const float pz = first.z() + steps(2, 0) * xf + steps(2, 1) * yf + steps(2, 2) * zf;
    const float inv_z = 1.0f / pz;  // used only where pz > 1e-3 (a plain division keeps the loop on vector lanes)
    const float uf = fx * px * inv_z + cx, vf = fy * py * inv_z + cy;
    // A voxel whose footprint reaches into the image takes the nearest border pixel: else a
    // surface seen only at the image's edge (the floor below a tilted camera, the whole lap long)
    // never gets the voxels on both sides of it and stays unmeshed.
    const float reach = reach_1m * inv_z;
    in_image_of[i] = (x < ex) & (y < ey) & (z < ez) & (pz > 1e-3f) & (uf >= -0.5f - reach) & (vf >= -0.5f - reach) &
                     (uf < u_max + reach) & (vf < v_max + reach);
    const int u = static_cast<int>(std::min(u_clamp, std::max(0.0f, uf + 0.5f)));  // NaN → 0
    const int v = static_cast<int>(std::min(v_clamp, std::max(0.0f, vf + 0.5f)));
    static_assert(DepthTiles::kTile == 8, "the tile of a pixel is taken by shifts");
    tile_of[i] = (v >> 3) * tiles_x + (u >> 3);
    out.inv_z[i] = inv_z, out.u[i] = u, out.v[i] = v;
    z_of[i] = pz;
  }
  // The tile's depth bounds (small enough to stay in cache) settle most voxels before the depth
  // image is read: behind the band of every pixel of the tile, or in front of it. A loop of its
  // own: the compiler does not gather on vector lanes.
  std::uint64_t candidates = 0;
  const float tau = truncation_;
  const float* bounds = tiles_.bounds();
  for (int i = 0; i < kVoxels; ++i) {
    const float lo = bounds[2 * tile_of[i]], hi = bounds[2 * tile_of[i] + 1], pz = z_of[i];
    const bool candidate = in_image_of[i] & (hi - pz > -tau) & (lo - pz <= front_limit);
    candidates |= static_cast<std::uint64_t>(candidate) << i;
  }
  return candidates;
}

std::size_t MarkFreeSpace(const DepthFrame& frame, const std::vector<TsdfBlock*>& blocks, const GridGeometry& g,
                          const TsdfOptions& o) {
  const VoxelProjector projector(frame, g, o);
  const bool has_confidence = !frame.confidence.empty();
  std::vector<std::size_t> marked(blocks.size(), 0);
  ParallelFor(blocks.size(), o.threads, [&](std::size_t bi) {
    TsdfBlock& block = *blocks[bi];
    std::size_t count = 0;
    projector.ForEachProjectedVoxel(
        block, /*in_front_matters=*/true, [](const TsdfVoxel& voxel) { return voxel.weight > 0.0f; },
        [&](TsdfVoxel& voxel, const Eigen::Vector3f& p, float inv_z, int u, int v, float depth) {
          const float along = (depth - p.z()) * p.norm() * inv_z;
          if (along <= o.TruncationDistance() || (o.free_space_distance > 0 && along > o.free_space_distance)) return;
          if (has_confidence && !(frame.confidence.ptr<float>(v)[u] >= 0.0f)) return;  // NaN: no confidence
          MarkFree(voxel, o);
          ++count;
        });
    if (count > 0) block.MarkChanged();  // free-space marks never hold inside: the summary stands
    marked[bi] = count;
  });
  std::size_t total = 0;
  for (std::size_t m : marked) total += m;
  return total;
}

}  // namespace confmap::internal
