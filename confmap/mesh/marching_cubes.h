// Surfaces out of a TSDF layer. Owns: marching cubes over the zero crossing (cubes spanning block
// borders included, vertices shared by edge so the mesh has no cracks and closed surfaces come out
// watertight), per-block mesh parts kept up to date from the layer's changes, vertex colour by
// intensity or by confidence, and the surface-voxel point cloud.
// Does not own: how the TSDF was built (tsdf/) or file formats (io/).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/core/mesh.h"
#include "confmap/mesh/voxel_confidence.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

enum class MeshColor { kGrey, kIntensity, kConfidence };
template <>
struct EnumNames<MeshColor> {
  static const std::vector<std::pair<MeshColor, std::string>>& Get();
};

struct MeshOptions {
  float min_weight = 1e-4f;     // voxels below this weight are treated as unobserved
  float min_confidence = 0.0f;  // voxels below this confidence are left out of meshes and voxel clouds
  MeshColor color = MeshColor::kIntensity;
  float confidence_min = 0.0f;  // VIBGYOR scale: violet at this confidence
  float confidence_max = 1.0f;  // VIBGYOR scale: red at this confidence
  int threads = 0;              // 0 = all cores
  // What a surface voxel reports as its confidence (ExtractSurfaceVoxels); the thresholds above
  // and the mesh's colours use the mean pixel confidence.
  VoxelConfidenceOptions voxel_confidence;

  // Throws naming `context`.field: a weight or confidence threshold that is not a finite number
  // (NaN would let every voxel through), a colour range that is not finite or not increasing, or
  // negative threads.
  void Validate(const std::string& context) const;
};

template <class V>
void VisitFields(V& v, MeshOptions& o) {
  v("min_weight", o.min_weight);
  v("min_confidence", o.min_confidence);
  v("color", o.color);
  v("confidence_min", o.confidence_min);
  v("confidence_max", o.confidence_max);
  v("threads", o.threads);
  v("voxel_confidence", o.voxel_confidence);
}

// Triangles CCW seen from free space; per-vertex normals (towards free space), colour and the
// interpolated confidence.
Mesh ExtractMesh(const TsdfLayer& layer, const MeshOptions& options);

// The cubes whose lowest corner lies in one block: vertices keyed by the cube edge they lie on, so
// parts of neighbouring blocks join without duplicates.
struct BlockMesh {
  std::vector<uint64_t> keys;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<float> confidence, intensity;
  std::vector<Eigen::Vector3i> triangles;  // into this block's vertices
};

// A mesh kept up to date block by block, as Voxblox and nvblox do for a live map: Update re-meshes
// only the blocks changed since its last call (ChangeConsumer::kMesh) and the neighbours whose
// border cubes read them. Assemble() is identical to ExtractMesh of the same layer.
class IncrementalMesher {
 public:
  explicit IncrementalMesher(const MeshOptions& options) : options_(options) { options.Validate("mesh"); }

  struct UpdateStats {
    std::size_t blocks_changed = 0;  // TSDF blocks changed since the last update
    std::size_t blocks_meshed = 0;   // blocks re-meshed: those and their lower neighbours
  };
  UpdateStats Update(TsdfLayer& layer);
  Mesh Assemble() const;  // the parts joined in block order, coloured
  std::size_t parts() const { return parts_.size(); }

 private:
  MeshOptions options_;
  std::map<BlockIndex, BlockMesh> parts_;  // ordered: parts join in block order; empty parts are not kept
};

// Voxels with |Φ| < μ/2: centres coloured on the VIBGYOR scale, with float properties
// `confidence`, `weight` and `distance`.
PointCloud ExtractSurfaceVoxels(const TsdfLayer& layer, const MeshOptions& options);

}  // namespace confmap
