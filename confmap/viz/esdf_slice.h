// A horizontal cut through an ESDF as a picture, for people checking what a planner will see.
// Owns: the slice's extent, pixel layout and colours. Does not own: the field (esdf/) or the
// colour scale itself (colormap.h).
#pragma once

#include <opencv2/core.hpp>

#include "confmap/esdf/esdf_layer.h"

namespace confmap {

struct EsdfSliceOptions {
  float height = 0.5f;         // metres, world z of the cut
  float max_distance = 2.0f;   // metres: red at this distance, violet at the surface
  int pixels_per_voxel = 4;
};

// CV_8UC3 BGR picture of the voxel row at `height`: world x to the right, world y up the image,
// one square per voxel over the x–y extent of the blocks the cut crosses. Observed free space on the
// VIBGYOR scale from 0 (violet) to max_distance (red), inside obstacles black, unknown dark grey.
// A map the cut misses gives a small dark grey picture.
cv::Mat RenderEsdfSlice(const EsdfLayer& esdf, const EsdfSliceOptions& options);

}  // namespace confmap
