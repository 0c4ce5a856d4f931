#include "confmap/viz/stereo_pictures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <spdlog/fmt/fmt.h>

#include "confmap/core/colormap.h"

namespace confmap {
namespace {

// The map's confidence scale (core/colormap.h) as an OpenCV BGR pixel.
cv::Vec3b VibgyorBgr(float t) {
  const Rgb rgb = Vibgyor(t, 0.0f, 1.0f);
  return {rgb[2], rgb[1], rgb[0]};
}

}  // namespace

cv::Mat FalseColour(const cv::Mat& values, float lo, float hi) {
  std::array<cv::Vec3b, 256> lut;
  for (int i = 0; i < 256; ++i) lut[i] = VibgyorBgr(i / 255.0f);
  cv::Mat out(values.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  const float scale = hi != lo ? 255.0f / (hi - lo) : 0.0f;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const float v = values.at<float>(y, x);
      if (std::isfinite(v)) out.at<cv::Vec3b>(y, x) = lut[static_cast<int>(std::clamp((v - lo) * scale, 0.0f, 255.0f))];
    }
  return out;
}

cv::Mat Fixed16(const cv::Mat& values, float scale) {
  cv::Mat out(values.size(), CV_16U);
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const float v = values.at<float>(y, x);
      out.at<uint16_t>(y, x) = std::isfinite(v) ? cv::saturate_cast<uint16_t>(v * scale) : 0;
    }
  return out;
}

namespace {

// The 1st and 99th percentiles of the finite values, so a few outliers do not flatten the picture.
std::pair<float, float> FiniteRange(const cv::Mat& values) {
  std::vector<float> finite;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x)
      if (std::isfinite(values.at<float>(y, x))) finite.push_back(values.at<float>(y, x));
  if (finite.empty()) return {0.0f, 1.0f};
  auto at = [&](double q) {
    auto it = finite.begin() + static_cast<std::ptrdiff_t>(q * (finite.size() - 1));
    std::nth_element(finite.begin(), it, finite.end());
    return *it;
  };
  return {at(0.01), at(0.99)};
}

cv::Mat Labelled(const cv::Mat& image, const std::string& label) {
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = image.clone();
  const double scale = std::max(0.5, bgr.cols / 900.0);
  cv::putText(bgr, label, cv::Point(10, static_cast<int>(30 * scale)), cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), static_cast<int>(2 * scale) + 1);
  return bgr;
}

}  // namespace

cv::Mat StereoPanel(const cv::Mat& left, const cv::Mat& disparity, const cv::Mat& confidence, const cv::Mat& depth) {
  const auto [dlo, dhi] = FiniteRange(disparity);
  const auto [zlo, zhi] = FiniteRange(depth);
  cv::Mat top, bottom, panel;
  cv::hconcat(Labelled(left, "left"), Labelled(FalseColour(disparity, dlo, dhi), "disparity"), top);
  cv::hconcat(Labelled(FalseColour(confidence, 0.0f, 1.0f), "confidence (violet low, red high)"),
              Labelled(FalseColour(depth, zhi, zlo), fmt::format("depth {:.2f} m (red) - {:.2f} m (violet)", zlo, zhi)), bottom);
  cv::vconcat(top, bottom, panel);
  return panel;
}

}  // namespace confmap
