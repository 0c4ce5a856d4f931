// Depth from disparity. Owns: Z = f·B/d with the confidence and range cut, and
// back-projection of the kept pixels to camera-frame points carrying their confidence and pixel.
// Does not own: where disparity or confidence come from, or what the map does with the points.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/core/mesh.h"

namespace confmap {

struct DepthOptions {
  float min_confidence = 0.2f;  // C_min; below it (or with no confidence) dropped
  float z_min = 0.1f;           // metres
  float z_max = 20.0f;          // metres
};

template <class V>
void VisitFields(V& v, DepthOptions& o) {
  v("min_confidence", o.min_confidence);
  v("z_min", o.z_min);
  v("z_max", o.z_max);
}

// Depth in metres (CV_32F, NaN where dropped) from a CV_32F disparity (NaN invalid). `confidence`
// may be empty (no confidence cut); otherwise pixels with C < min_confidence or NaN C are dropped.
// Also dropped: d ≤ 0 and Z outside [z_min, z_max]. Throws confmap::Error on bad arguments.
cv::Mat DisparityToDepth(const cv::Mat& disparity, const cv::Mat& confidence, double focal, double baseline,
                         const DepthOptions& options);

struct StereoPoint {
  Eigen::Vector3f position;  // camera frame, metres
  float confidence;          // NaN if no confidence was given
  float u, v;                // pixel
};

// Points of every finite depth pixel, row-major order.
std::vector<StereoPoint> BackProject(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera);

// A PointCloud with `confidence`, `u`, `v` float properties; coloured from `image` (8-bit grey or
// BGR, same size as the depth) if given, else uncoloured.
PointCloud ToPointCloud(const std::vector<StereoPoint>& points, const cv::Mat& image = cv::Mat());

}  // namespace confmap
