#include "confmap/viz/esdf_slice.h"

#include <algorithm>
#include <climits>

#include "confmap/core/colormap.h"

namespace confmap {

cv::Mat RenderEsdfSlice(const EsdfLayer& esdf, const EsdfSliceOptions& options) {
  const GridGeometry& g = esdf.geometry();
  const cv::Vec3b unknown(40, 40, 40), inside(0, 0, 0);
  const int64_t vz = g.VoxelOf(Eigen::Vector3f(0, 0, options.height)).z;
  const int block_z = static_cast<int>(FloorDiv(vz, g.voxels_per_side()));
  int bx0 = INT_MAX, by0 = INT_MAX, bx1 = INT_MIN, by1 = INT_MIN;
  for (const BlockIndex& b : esdf.SortedIndices()) {
    if (b.z != block_z) continue;
    bx0 = std::min(bx0, b.x), by0 = std::min(by0, b.y), bx1 = std::max(bx1, b.x), by1 = std::max(by1, b.y);
  }
  const int scale = std::max(1, options.pixels_per_voxel);
  if (bx0 > bx1) return cv::Mat(8 * scale, 8 * scale, CV_8UC3, cv::Scalar(unknown[0], unknown[1], unknown[2]));
  const int n = g.voxels_per_side();
  const int64_t x0 = int64_t{bx0} * n, y0 = int64_t{by0} * n;
  const int cols = (bx1 - bx0 + 1) * n, rows = (by1 - by0 + 1) * n;
  cv::Mat image(rows * scale, cols * scale, CV_8UC3, cv::Scalar(unknown[0], unknown[1], unknown[2]));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const EsdfVoxel* v = esdf.FindVoxel({x0 + c, y0 + (rows - 1 - r), vz});
      if (!v || !v->observed()) continue;
      cv::Vec3b colour = inside;
      if (v->distance >= 0.0f) {
        const Rgb rgb = Vibgyor(v->distance, 0.0f, options.max_distance);
        colour = cv::Vec3b(rgb[2], rgb[1], rgb[0]);
      }
      image(cv::Rect(c * scale, r * scale, scale, scale)).setTo(cv::Scalar(colour[0], colour[1], colour[2]));
    }
  return image;
}

}  // namespace confmap
