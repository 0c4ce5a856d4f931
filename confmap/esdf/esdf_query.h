// What a planner asks an ESDF. Owns: distance, gradient and nearest-surface confidence at arbitrary
// world points (trilinear between voxel centres where all eight are observed, the nearest voxel
// otherwise), batched; the ESDF as a voxel point cloud.
// Does not own: building the field (esdf_integrator.h) or pictures (viz/esdf_slice.h).
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "confmap/esdf/esdf_layer.h"
#include "confmap/core/mesh.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

struct EsdfSample {
  bool observed = false;  // false: unknown space; distance and gradient say nothing
  float distance = NAN;   // metres, negative inside obstacles, ±max_distance beyond reach of any surface
  Eigen::Vector3f gradient = Eigen::Vector3f::Zero();  // ∂distance/∂p: points away from the nearest surface
  float confidence = NAN;  // TSDF confidence of the nearest surface voxel; NaN if none within reach or no TSDF
};

// `tsdf` (may be null) supplies the confidence of the nearest surface voxel.
EsdfSample QueryEsdf(const EsdfLayer& esdf, const TsdfLayer* tsdf, const Eigen::Vector3f& point);

// The same for many points (results in the order of `points`), on `threads` threads (0 = all cores).
std::vector<EsdfSample> QueryEsdf(const EsdfLayer& esdf, const TsdfLayer* tsdf, const std::vector<Eigen::Vector3f>& points,
                                  int threads = 1);

// Every observed voxel centre (metres) with the float property `distance`, in block order.
PointCloud ExtractEsdfCloud(const EsdfLayer& esdf);

}  // namespace confmap
