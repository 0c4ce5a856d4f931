// Ray-casting TSDF integration as Voxblox's "merged" integrator: the frame's points are bundled
// per voxel (mean point, mean confidence and intensity), and one ray per bundle walks the voxels
// from q − τ (from the camera, with carving) to q + τ. Updates are gathered per block and applied
// in bundle order, so the result does not depend on the thread count.
#pragma once

#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap::internal {

class RaycastIntegrator : public TsdfIntegrator {
 public:
  using TsdfIntegrator::TsdfIntegrator;
  IntegrationStats Integrate(const DepthFrame& frame, TsdfLayer& layer) const override;
};

}  // namespace confmap::internal
