#include "confmap/viz/esdf_slice.h"

#include <algorithm>
#include <climits>
#include <cmath>

#include "confmap/core/colormap.h"

namespace confmap {

EsdfSliceGrid SampleEsdfSlice(const EsdfLayer& esdf, float height) {
  const GridGeometry& g = esdf.geometry();
  const int64_t vz = g.VoxelOf(Eigen::Vector3f(0, 0, height)).z;
  const int block_z = static_cast<int>(FloorDiv(vz, g.voxels_per_side()));
  int bx0 = INT_MAX, by0 = INT_MAX, bx1 = INT_MIN, by1 = INT_MIN;
  for (const BlockIndex& b : esdf.SortedIndices()) {
    if (b.z != block_z) continue;
    bx0 = std::min(bx0, b.x), by0 = std::min(by0, b.y), bx1 = std::max(bx1, b.x), by1 = std::max(by1, b.y);
  }
  EsdfSliceGrid grid;
  if (bx0 > bx1) return grid;
  const int n = g.voxels_per_side();
  const int64_t x0 = int64_t{bx0} * n, y0 = int64_t{by0} * n;
  grid.nx = (bx1 - bx0 + 1) * n;
  grid.ny = (by1 - by0 + 1) * n;
  grid.cell = g.voxel_size();
  grid.x0 = static_cast<float>(x0) * grid.cell;
  grid.y0 = static_cast<float>(y0) * grid.cell;
  grid.z = (static_cast<float>(vz) + 0.5f) * grid.cell;
  grid.values.assign(static_cast<std::size_t>(grid.nx) * grid.ny, std::numeric_limits<float>::quiet_NaN());
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const EsdfVoxel* v = esdf.FindVoxel({x0 + i, y0 + j, vz});
      if (v && v->observed()) grid.values[static_cast<std::size_t>(j) * grid.nx + i] = v->distance;
    }
  return grid;
}

cv::Mat RenderEsdfSlice(const EsdfLayer& esdf, const EsdfSliceOptions& options) {
  const cv::Scalar unknown(40, 40, 40), inside(0, 0, 0);
  const int scale = std::max(1, options.pixels_per_voxel);
  const EsdfSliceGrid grid = SampleEsdfSlice(esdf, options.height);
  if (grid.empty()) return cv::Mat(8 * scale, 8 * scale, CV_8UC3, unknown);
  cv::Mat image(grid.ny * scale, grid.nx * scale, CV_8UC3, unknown);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const float d = grid.At(i, j);
      if (std::isnan(d)) continue;
      cv::Scalar colour = inside;
      if (d >= 0.0f) {
        const Rgb rgb = Vibgyor(d, 0.0f, options.max_distance);
        colour = cv::Scalar(rgb[2], rgb[1], rgb[0]);
      }
      image(cv::Rect(i * scale, (grid.ny - 1 - j) * scale, scale, scale)).setTo(colour);
    }
  return image;
}

}  // namespace confmap
