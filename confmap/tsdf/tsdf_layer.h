// The TSDF layer: blocks of TsdfVoxel. Its own header so that consumers of the map (meshing, the
// ESDF, writers) see the storage without the integrators.
#pragma once

#include "confmap/map/layer.h"
#include "confmap/map/voxels.h"

namespace confmap {

using TsdfLayer = Layer<TsdfVoxel>;

}  // namespace confmap
