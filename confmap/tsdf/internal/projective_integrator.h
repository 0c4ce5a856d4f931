// Projective TSDF integration (KinectFusion / nvblox style): every voxel of every block near the
// frame's surfaces, with carving every already-allocated block in the view frustum that holds inside
// voxels, and with allocate_free_space every block the viewing rays cross in front of the band, is
// projected into the depth image and updated from the pixel it lands on (nearest pixel).
#pragma once

#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap::internal {

class ProjectiveIntegrator : public TsdfIntegrator {
 public:
  using TsdfIntegrator::TsdfIntegrator;
  IntegrationStats Integrate(const DepthFrame& frame, TsdfLayer& layer) const override;
};

}  // namespace confmap::internal
