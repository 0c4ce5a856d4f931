// Pictures of a map without a display: a perspective software rasteriser (z-buffer, Lambert
// shading) that draws the mesh coloured by confidence on the VIBGYOR scale, framed on the map's
// extent, with a colour bar — the method's figures, as top.png and side.png.
// Owns: the views' cameras, the rasteriser and the colour bar. Does not own: the colour scale
// (colormap.h) or the map itself.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "confmap/core/mesh.h"

namespace confmap {

enum class MapView {
  kTop,   // from above, 60° below the horizon, looking along +y (world x to the right)
  kSide,  // from the side, 20° below the horizon, looking along +y
};

struct MapRenderOptions {
  int width = 1600;  // pixels; the height follows what is drawn (at most 3/4 of the width)
  float confidence_min = 0.0f, confidence_max = 1.0f;  // the VIBGYOR scale (MeshOptions' range)
  bool colour_bar = true;
};

// CV_8UC3 BGR picture (OpenCV order, for cv::imwrite) on white, cut to the rows the map covers
// and room for the bar. Faces turned away from the camera
// are culled, so the near walls of a tank seen from outside do not hide its inside. A mesh
// without confidence is grey; an empty mesh gives the white picture with its colour bar.
cv::Mat RenderMapView(const Mesh& mesh, MapView view, const MapRenderOptions& options);

// Writes a PNG atomically (encode in memory, then temp file and rename).
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace confmap
