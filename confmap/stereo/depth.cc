#include "confmap/stereo/depth.h"

#include <cmath>
#include <limits>

#include "confmap/core/error.h"

namespace confmap {

cv::Mat DisparityToDepth(const cv::Mat& disparity, const cv::Mat& confidence, double focal, double baseline,
                         const DepthOptions& options) {
  if (disparity.empty() || disparity.type() != CV_32F) Fail("depth: expected a CV_32F disparity map");
  if (!confidence.empty() && (confidence.type() != CV_32F || confidence.size() != disparity.size()))
    Fail("depth: the confidence map must be CV_32F and the disparity's size");
  if (!(focal > 0) || !(baseline > 0))
    Fail("depth: focal length and baseline must be positive, got f = {}, B = {}", focal, baseline);
  if (!(options.z_min >= 0 && options.z_max > options.z_min))
    Fail("depth: expected 0 ≤ z_min < z_max, got z_min = {}, z_max = {}", options.z_min, options.z_max);
  const float fb = static_cast<float>(focal * baseline);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat depth(disparity.size(), CV_32F);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    const float* c = confidence.empty() ? nullptr : confidence.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const float value = fb / d[x];
      const bool keep = d[x] > 0 && (!c || c[x] >= options.min_confidence) && value >= options.z_min &&
                        value <= options.z_max;  // NaN d or c compare false
      z[x] = keep ? value : nan;
    }
  }
  return depth;
}

std::vector<StereoPoint> BackProject(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera) {
  if (depth.empty() || depth.type() != CV_32F) Fail("depth: expected a CV_32F depth map");
  if (!confidence.empty() && (confidence.type() != CV_32F || confidence.size() != depth.size()))
    Fail("depth: the confidence map must be CV_32F and the depth's size");
  camera.Validate("depth: camera");
  std::vector<StereoPoint> points;
  for (int y = 0; y < depth.rows; ++y) {
    const float* z = depth.ptr<float>(y);
    const float* c = confidence.empty() ? nullptr : confidence.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (!std::isfinite(z[x])) continue;
      const Eigen::Vector3d p = camera.Backproject(x, y, z[x]);
      points.push_back({p.cast<float>(), c ? c[x] : std::numeric_limits<float>::quiet_NaN(), static_cast<float>(x),
                        static_cast<float>(y)});
    }
  }
  return points;
}

PointCloud ToPointCloud(const std::vector<StereoPoint>& points, const cv::Mat& image) {
  PointCloud cloud;
  cloud.points.reserve(points.size());
  PointCloud::Property confidence{"confidence", {}}, u{"u", {}}, v{"v", {}};
  for (const auto& p : points) {
    cloud.points.push_back(p.position);
    confidence.values.push_back(p.confidence);
    u.values.push_back(p.u);
    v.values.push_back(p.v);
    if (!image.empty()) {
      const int x = static_cast<int>(p.u), y = static_cast<int>(p.v);
      if (x < 0 || y < 0 || x >= image.cols || y >= image.rows) Fail("depth: point pixel outside the colour image");
      if (image.channels() == 3) {
        const cv::Vec3b bgr = image.at<cv::Vec3b>(y, x);
        cloud.colors.push_back({bgr[2], bgr[1], bgr[0]});
      } else {
        const uint8_t g = image.at<uint8_t>(y, x);
        cloud.colors.push_back({g, g, g});
      }
    }
  }
  cloud.properties = {std::move(confidence), std::move(u), std::move(v)};
  return cloud;
}

}  // namespace confmap
