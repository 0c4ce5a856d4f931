// Plots of a map's confidence as pictures: the sparsification curve (how the mean error of the
// kept surface voxels falls as the least confident are dropped) and the confidence histogram.
// and lines against a common x (an exploration's coverage against the path flown).
// Owns: the plots' layout. Does not own: computing the curves (eval/sparsification.h).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace confmap {

// The sparsification of the map's confidence against its error: mean error of the most confident
// fraction of surface voxels, beside the oracle's ranking and a random one.
struct SparsificationPlot {
  std::vector<double> fractions, curve, optimal;  // metres
  double random = 0;                              // the flat mean of a random ranking
};

// CV_8UC3 BGR, width × 3/4 width: confidence (blue), oracle (green), random (grey dashed); error in mm.
cv::Mat PlotSparsification(const SparsificationPlot& plot, int width = 800);

// A line of a PlotLines plot.
struct PlotSeries {
  std::string label;
  std::vector<double> y;  // one per x
  cv::Scalar colour;      // BGR
};

// CV_8UC3 BGR, width × 3/4 width: each series against `x`, y from 0 to y_max, with its label.
cv::Mat PlotLines(const std::vector<double>& x, const std::vector<PlotSeries>& series, const std::string& x_label,
                  const std::string& y_label, double y_max, int width = 800);

// CV_8UC3 BGR: `bins` bars over [lo, hi], each coloured by its confidence on the VIBGYOR scale;
// NaN values are not counted.
cv::Mat PlotConfidenceHistogram(const std::vector<float>& confidence, float lo, float hi, int bins = 20, int width = 800);

}  // namespace confmap
