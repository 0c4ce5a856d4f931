// A horizontal cut through an ESDF, as numbers (for the browser viewer) and as a picture, for
// people checking what a planner will see.
// Owns: the slice's extent, cell layout and colours. Does not own: the field (esdf/) or the
// colour scale itself (colormap.h).
#pragma once

#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/esdf/esdf_layer.h"

namespace confmap {

struct EsdfSliceOptions {
  float height = 0.5f;         // metres, world z of the cut
  float max_distance = 2.0f;   // metres: red at this distance, violet at the surface
  int pixels_per_voxel = 4;
};

// The voxel row at a height over the x–y extent of the blocks the cut crosses: cell (i, j) is
// the voxel covering [x0 + i·cell, x0 + (i+1)·cell) × [y0 + j·cell, …) in the map frame.
struct EsdfSliceGrid {
  int nx = 0, ny = 0;
  float x0 = 0, y0 = 0, cell = 0;
  float z = 0;                // the voxels' centre height
  std::vector<float> values;  // distance (m, negative inside), x fastest; NaN unobserved

  float At(int i, int j) const { return values[static_cast<std::size_t>(j) * nx + i]; }
  bool empty() const { return values.empty(); }
};

// The cut at `height`; empty where the map has no block at that height.
EsdfSliceGrid SampleEsdfSlice(const EsdfLayer& esdf, float height);

// CV_8UC3 BGR picture of SampleEsdfSlice: world x to the right, world y up the image, one square
// per voxel. Observed free space on the VIBGYOR scale from 0 (violet) to max_distance (red), inside
// obstacles black, unknown dark grey. A map the cut misses gives a small dark grey picture.
cv::Mat RenderEsdfSlice(const EsdfLayer& esdf, const EsdfSliceOptions& options);

}  // namespace confmap
