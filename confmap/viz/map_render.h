// Pictures of a map without a display: an orthographic software rasteriser that draws the mesh in
// grey (Lambert shading, back faces culled so walls facing away do not hide the inside) and the
// confidence-coloured surface voxels on top where they are visible — the top and side views of
// the method's figures. Does not own: colour scales (colormap.h) or the map itself.
#pragma once

#include <opencv2/core.hpp>

#include "confmap/core/mesh.h"

namespace confmap {

enum class MapView {
  kTop,   // looking down −z, world x to the right, world y up the image
  kSide,  // looking along +y, world x to the right, world z up the image
};

struct MapRenderOptions {
  int width = 1600;          // pixels; height follows the map's extent
  float voxel_size = 0.05f;  // metres: size of a surface-voxel square
  bool draw_voxels = true;
};

// CV_8UC3 BGR picture (OpenCV order, for cv::imwrite). Empty maps give a small blank picture.
cv::Mat RenderMapView(const Mesh& mesh, const PointCloud& voxels, MapView view, const MapRenderOptions& options);

// Writes a PNG atomically (encode in memory, then temp file and rename).
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace confmap
