#include "confmap/mesh/marching_cubes.h"

#include <array>
#include <cmath>
#include <functional>
#include <unordered_map>

#include <Eigen/Geometry>  // cross products

#include "confmap/core/colormap.h"
#include "confmap/core/error.h"
#include "confmap/core/parallel.h"

namespace confmap {

const std::vector<std::pair<MeshColor, std::string>>& EnumNames<MeshColor>::Get() {
  static const std::vector<std::pair<MeshColor, std::string>> names{
      {MeshColor::kGrey, "grey"}, {MeshColor::kIntensity, "intensity"}, {MeshColor::kConfidence, "confidence"}};
  return names;
}

void MeshOptions::Validate(const std::string& context) const {
  if (!(std::isfinite(min_weight) && min_weight >= 0))
    Fail("{}.min_weight: expected a finite weight of 0 or more, got {}", context, min_weight);
  if (!std::isfinite(min_confidence)) Fail("{}.min_confidence: expected a finite number, got {}", context, min_confidence);
  if (!std::isfinite(confidence_min)) Fail("{}.confidence_min: expected a finite number, got {}", context, confidence_min);
  if (!(std::isfinite(confidence_max) && confidence_max > confidence_min))
    Fail("{}.confidence_max: must be finite and exceed {}.confidence_min ({}), got {}", context, context, confidence_min,
         confidence_max);
  if (threads < 0) Fail("{}.threads: expected 0 (all cores) or more, got {}", context, threads);
  const VoxelConfidenceOptions& c = voxel_confidence;
  if (!(std::isfinite(c.spread_voxels) && c.spread_voxels > 0))
    Fail("{}.voxel_confidence.spread_voxels: expected a positive number of voxels, got {}", context, c.spread_voxels);
  if (!(std::isfinite(c.prior_spread_voxels) && c.prior_spread_voxels >= 0))
    Fail("{}.voxel_confidence.prior_spread_voxels: expected 0 or more voxels, got {}", context, c.prior_spread_voxels);
  if (!(std::isfinite(c.neighbourhood_voxels) && c.neighbourhood_voxels >= 1 && c.neighbourhood_voxels <= 16))
    Fail("{}.voxel_confidence.neighbourhood_voxels: expected a radius of 1 to 16 voxels, got {}", context,
         c.neighbourhood_voxels);
  if (!(std::isfinite(c.neighbour_min_weight) && c.neighbour_min_weight >= 0))
    Fail("{}.voxel_confidence.neighbour_min_weight: expected a finite weight of 0 or more, got {}", context,
         c.neighbour_min_weight);
  if (!std::isfinite(c.neighbour_min_confidence))
    Fail("{}.voxel_confidence.neighbour_min_confidence: expected a finite number, got {}", context,
         c.neighbour_min_confidence);
}

namespace {

// Cube corner i sits at offset (i & 1, i >> 1 & 1, i >> 2 & 1). Edge e joins corners kEdge[e];
// its axis is the bit in which they differ.
struct CubeTables {
  std::array<std::array<int, 2>, 12> edge{};
  std::array<std::vector<std::array<int, 3>>, 256> triangles;  // edge ids per triangle

  // The triangle table is derived, not typed in: on each cube face the iso-line cuts off every
  // run of inside (negative) corners, walking the face counter-clockwise; the face segments chain
  // into closed loops that are fanned into triangles. A face's decision depends only on its four
  // corners, so the two cubes sharing a face always agree and the surface has no cracks.
  CubeTables() {
    int e = 0;
    int edge_of[8][8];
    for (int axis = 0; axis < 3; ++axis)
      for (int c = 0; c < 8; ++c)
        if (!(c >> axis & 1)) {
          edge[e] = {c, c | 1 << axis};
          edge_of[c][c | 1 << axis] = edge_of[c | 1 << axis][c] = e;
          ++e;
        }
    std::array<std::array<int, 4>, 6> faces;
    int f = 0;
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      for (int side = 0; side < 2; ++side) {
        const int base = side << a;
        std::array<int, 4> q = {base, base | 1 << b, base | 1 << b | 1 << c, base | 1 << c};  // CCW about +a
        if (side == 0) std::swap(q[1], q[3]);                                              // CCW about −a
        faces[f++] = q;
      }
    }
    for (int cube = 0; cube < 256; ++cube) {
      auto inside = [&](int corner) { return (cube >> corner & 1) != 0; };
      int next[12];
      std::fill(std::begin(next), std::end(next), -1);
      for (const auto& q : faces) {
        for (int i = 0; i < 4; ++i) {
          if (!inside(q[i]) || inside(q[(i + 3) % 4])) continue;  // i starts a run of inside corners
          int j = i;
          while (inside(q[(j + 1) % 4])) j = (j + 1) % 4;
          next[edge_of[q[(i + 3) % 4]][q[i]]] = edge_of[q[j]][q[(j + 1) % 4]];
        }
      }
      bool used[12] = {};
      for (int start = 0; start < 12; ++start) {
        if (next[start] < 0 || used[start]) continue;
        std::vector<int> loop;
        for (int cur = start; !used[cur]; cur = next[cur]) {
          used[cur] = true;
          loop.push_back(cur);
        }
        for (std::size_t k = 1; k + 1 < loop.size(); ++k) triangles[cube].push_back({loop[0], loop[k], loop[k + 1]});
      }
    }
    // Orient so that triangles face free space: check the single-inside-corner case once.
    const auto& t = triangles[1][0];
    auto mid = [&](int edge_id) {
      Eigen::Vector3f p = Eigen::Vector3f::Zero();
      for (int corner : edge[edge_id]) p += Eigen::Vector3f(corner & 1, corner >> 1 & 1, corner >> 2 & 1);
      return Eigen::Vector3f(p * 0.5f);
    };
    const Eigen::Vector3f n = (mid(t[1]) - mid(t[0])).cross(mid(t[2]) - mid(t[0]));
    if (n.dot(Eigen::Vector3f(1, 1, 1)) < 0)  // corner 0 is inside: normals must point away from it
      for (auto& list : triangles)
        for (auto& tri : list) std::swap(tri[1], tri[2]);
  }
};

const CubeTables& Tables() {
  static const CubeTables tables;
  return tables;
}

// A mesh vertex is identified by the cube edge it lies on: the global index of the edge's lower
// corner and its axis, packed into 64 bits.
uint64_t EdgeKey(const GlobalVoxelIndex& v, int axis) {
  constexpr int64_t kBias = int64_t{1} << 19;  // ±524288 voxels per axis
  constexpr uint64_t kMask = (uint64_t{1} << 20) - 1;
  return (uint64_t(v.x + kBias) & kMask) << 42 | (uint64_t(v.y + kBias) & kMask) << 22 |
         (uint64_t(v.z + kBias) & kMask) << 2 | uint64_t(axis);
}

void MeshBlock(const TsdfLayer& layer, const TsdfLayer::BlockType& block, float min_weight, float min_confidence,
               BlockMesh& out) {
  const GridGeometry& g = layer.geometry();
  const int n = g.voxels_per_side();
  const CubeTables& tables = Tables();
  std::unordered_map<uint64_t, int> local;
  const TsdfVoxel* corners[8];
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const GlobalVoxelIndex base = g.GlobalOf(block.index(), {x, y, z});
        const bool interior = x + 1 < n && y + 1 < n && z + 1 < n;
        int cube = 0;
        bool complete = true;
        for (int c = 0; c < 8 && complete; ++c) {
          const int dx = c & 1, dy = c >> 1 & 1, dz = c >> 2 & 1;
          corners[c] = interior ? &block.voxel(g.LinearIndex({x + dx, y + dy, z + dz}))
                                : layer.FindVoxel(GlobalVoxelIndex{base.x + dx, base.y + dy, base.z + dz});
          if (!corners[c] || corners[c]->weight < min_weight || corners[c]->confidence < min_confidence) complete = false;
          else if (corners[c]->distance < 0.0f) cube |= 1 << c;
        }
        if (!complete || cube == 0 || cube == 255) continue;
        for (const auto& tri : tables.triangles[cube]) {
          Eigen::Vector3i ids;
          for (int k = 0; k < 3; ++k) {
            const auto [c0, c1] = tables.edge[tri[k]];
            const int axis = (c0 ^ c1) == 1 ? 0 : (c0 ^ c1) == 2 ? 1 : 2;
            const GlobalVoxelIndex lower{base.x + (c0 & 1), base.y + (c0 >> 1 & 1), base.z + (c0 >> 2 & 1)};
            const uint64_t key = EdgeKey(lower, axis);
            auto [it, inserted] = local.try_emplace(key, static_cast<int>(out.vertices.size()));
            if (inserted) {
              const TsdfVoxel& a = *corners[c0];
              const TsdfVoxel& b = *corners[c1];
              const float t = a.distance / (a.distance - b.distance);
              Eigen::Vector3f p = g.VoxelCenter(lower);
              p[axis] += t * g.voxel_size();
              out.keys.push_back(key);
              out.vertices.push_back(p);
              out.confidence.push_back(a.confidence + t * (b.confidence - a.confidence));
              out.intensity.push_back(a.intensity + t * (b.intensity - a.intensity));
            }
            ids[k] = it->second;
          }
          out.triangles.push_back(ids);
        }
      }
}


// Joins parts given in block order; a vertex on a block border was made by both blocks and is
// kept once.
template <class Parts>
Mesh JoinParts(const Parts& parts, const MeshOptions& options) {
  Mesh mesh;
  std::unordered_map<uint64_t, int> global;
  std::vector<float> intensity;
  for (const BlockMesh& part : parts) {
    std::vector<int> remap(part.vertices.size());
    for (std::size_t v = 0; v < part.vertices.size(); ++v) {
      auto [it, inserted] = global.try_emplace(part.keys[v], static_cast<int>(mesh.vertices.size()));
      if (inserted) {
        mesh.vertices.push_back(part.vertices[v]);
        mesh.confidence.push_back(part.confidence[v]);
        intensity.push_back(part.intensity[v]);
      }
      remap[v] = it->second;
    }
    for (const auto& t : part.triangles) mesh.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  }
  mesh.normals.assign(mesh.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) mesh.normals[t[k]] += n;  // area-weighted
  }
  for (auto& n : mesh.normals) n.normalize();
  mesh.colors.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    switch (options.color) {
      case MeshColor::kGrey:
        mesh.colors[v] = {180, 180, 180};
        break;
      case MeshColor::kIntensity: {
        const auto i = static_cast<uint8_t>(std::clamp(intensity[v] + 0.5f, 0.0f, 255.0f));
        mesh.colors[v] = {i, i, i};
        break;
      }
      case MeshColor::kConfidence:
        mesh.colors[v] = Vibgyor(mesh.confidence[v], options.confidence_min, options.confidence_max);
        break;
    }
  }
  return mesh;
}

// Meshes the blocks at `indices` in parallel, one part each.
std::vector<BlockMesh> MeshBlocks(const TsdfLayer& layer, const std::vector<BlockIndex>& indices, const MeshOptions& options) {
  std::vector<BlockMesh> parts(indices.size());
  ParallelFor(indices.size(), options.threads, [&](std::size_t i) {
    MeshBlock(layer, *layer.Find(indices[i]), options.min_weight, options.min_confidence, parts[i]);
  });
  return parts;
}

}  // namespace

Mesh ExtractMesh(const TsdfLayer& layer, const MeshOptions& options) {
  options.Validate("mesh");
  return JoinParts(MeshBlocks(layer, layer.SortedIndices(), options), options);
}

IncrementalMesher::UpdateStats IncrementalMesher::Update(TsdfLayer& layer) {
  UpdateStats stats;
  const std::vector<BlockIndex> changed = layer.TakeChanged(ChangeConsumer::kMesh);
  stats.blocks_changed = changed.size();
  // A block's cubes reach one voxel into its +x, +y and +z neighbours, so a change reaches the
  // cubes of the blocks at −1 on any of those axes.
  std::vector<BlockIndex> dirty;
  for (const BlockIndex& c : changed)
    for (int d = 0; d < 8; ++d) {
      const BlockIndex b{c.x - (d & 1), c.y - (d >> 1 & 1), c.z - (d >> 2 & 1)};
      if (layer.Find(b)) dirty.push_back(b);
    }
  std::sort(dirty.begin(), dirty.end());
  dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
  std::vector<BlockMesh> fresh = MeshBlocks(layer, dirty, options_);
  for (std::size_t i = 0; i < dirty.size(); ++i) {
    if (fresh[i].triangles.empty()) parts_.erase(dirty[i]);
    else parts_[dirty[i]] = std::move(fresh[i]);
  }
  // Blocks removed from the layer take their part with them.
  for (auto it = parts_.begin(); it != parts_.end();) it = layer.Find(it->first) ? std::next(it) : parts_.erase(it);
  stats.blocks_meshed = dirty.size();
  return stats;
}

Mesh IncrementalMesher::Assemble() const {
  std::vector<std::reference_wrapper<const BlockMesh>> ordered;
  ordered.reserve(parts_.size());
  for (const auto& [index, part] : parts_) ordered.push_back(part);
  return JoinParts(ordered, options_);
}

PointCloud ExtractSurfaceVoxels(const TsdfLayer& layer, const MeshOptions& options) {
  options.Validate("mesh");
  const GridGeometry& g = layer.geometry();
  // The voxels exported and those the confidence's neighbourhoods are made of (which do not hang on
  // the thresholds of the export, so a voxel reports the same in every export).
  std::vector<GlobalVoxelIndex> surface;
  std::vector<const TsdfVoxel*> kept;  // the exported voxel, null for a neighbour only
  for (const BlockIndex& index : layer.SortedIndices()) {
    const auto& block = *layer.Find(index);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const TsdfVoxel& v = block.voxel(i);
      if (std::abs(v.distance) >= 0.5f * g.voxel_size()) continue;
      const bool exported = v.weight >= options.min_weight && v.confidence >= options.min_confidence;
      if (!exported && !IsNeighbourhoodVoxel(v, options.voxel_confidence)) continue;
      surface.push_back(g.GlobalOf(index, g.FromLinear(i)));
      kept.push_back(exported ? &v : nullptr);
    }
  }
  const std::vector<float> confidence = ReportedConfidences(layer, surface, options.voxel_confidence);
  PointCloud cloud;
  cloud.properties = {{"confidence", {}}, {"weight", {}}, {"distance", {}}, {"distance_std", {}}, {"observations", {}}};
  for (std::size_t k = 0; k < surface.size(); ++k) {
    if (!kept[k]) continue;
    const TsdfVoxel& v = *kept[k];
    cloud.points.push_back(g.VoxelCenter(surface[k]));
    cloud.colors.push_back(Vibgyor(confidence[k], options.confidence_min, options.confidence_max));
    cloud.properties[0].values.push_back(confidence[k]);
    cloud.properties[1].values.push_back(v.weight);
    cloud.properties[2].values.push_back(v.distance);
    cloud.properties[3].values.push_back(std::sqrt(v.distance_variance));  // NaN: unknown
    cloud.properties[4].values.push_back(static_cast<float>(v.observations));
  }
  return cloud;
}

}  // namespace confmap
