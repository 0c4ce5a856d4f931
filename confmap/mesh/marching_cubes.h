// Surfaces out of a TSDF layer. Owns: marching cubes over the zero crossing (cubes spanning block
// borders included, vertices shared by edge so the mesh has no cracks and closed surfaces come out
// watertight), vertex colour by intensity or by confidence, and the surface-voxel point cloud.
// Does not own: how the TSDF was built (tsdf/) or file formats (io/).
#pragma once

#include "confmap/core/options.h"
#include "confmap/core/mesh.h"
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
};

template <class V>
void VisitFields(V& v, MeshOptions& o) {
  v("min_weight", o.min_weight);
  v("min_confidence", o.min_confidence);
  v("color", o.color);
  v("confidence_min", o.confidence_min);
  v("confidence_max", o.confidence_max);
  v("threads", o.threads);
}

// Triangles CCW seen from free space; per-vertex normals (towards free space), colour and the
// interpolated confidence.
Mesh ExtractMesh(const TsdfLayer& layer, const MeshOptions& options);

// Voxels with |Φ| < μ/2: centres coloured on the VIBGYOR scale, with float properties
// `confidence`, `weight` and `distance`.
PointCloud ExtractSurfaceVoxels(const TsdfLayer& layer, const MeshOptions& options);

}  // namespace confmap
