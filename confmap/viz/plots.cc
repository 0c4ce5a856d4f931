#include "confmap/viz/plots.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "confmap/core/colormap.h"

namespace confmap {
namespace {

const cv::Scalar kInk(40, 40, 40);

// The plot area inside margins, and text drawn at a size that follows the picture's.
struct Axes {
  cv::Mat image;
  cv::Rect area;
  double font = 0.5;

  explicit Axes(int width) : image(width * 3 / 4, width, CV_8UC3, cv::Scalar(255, 255, 255)) {
    font = width / 1600.0 + 0.1;
    area = cv::Rect(width / 8, image.rows / 10, width * 6 / 8, image.rows * 7 / 10);
    cv::rectangle(image, area, kInk);
  }
  cv::Point At(double x, double y, double y_max) const {  // x in [0, 1], y in [0, y_max]
    return {area.x + static_cast<int>(x * area.width), area.y + area.height - static_cast<int>(y / y_max * area.height)};
  }
  void Text(const std::string& text, cv::Point at, const cv::Scalar& colour = kInk) {
    cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, font, colour, 1, cv::LINE_AA);
  }
  void Labels(const std::string& x, const std::string& y, double y_max, const char* y_format) {
    Text(x, {area.x + area.width / 2 - 60, image.rows - image.rows / 30});
    Text(y, {area.x, area.y - image.rows / 30});
    Text("0", {area.x - 25, area.y + area.height + 5});
    Text(fmt::format(fmt::runtime(y_format), y_max), {area.x - image.cols / 9, area.y + 10});
  }
};

void Polyline(Axes& axes, const std::vector<double>& x, const std::vector<double>& y, double y_max, const cv::Scalar& colour) {
  for (std::size_t i = 1; i < x.size() && i < y.size(); ++i)
    cv::line(axes.image, axes.At(x[i - 1], y[i - 1], y_max), axes.At(x[i], y[i], y_max), colour, 2, cv::LINE_AA);
}

}  // namespace

cv::Mat PlotSparsification(const SparsificationPlot& plot, int width) {
  Axes axes(width);
  double y_max = plot.random;
  for (double v : plot.curve) y_max = std::max(y_max, v);
  for (double v : plot.optimal) y_max = std::max(y_max, v);
  y_max = std::max(1.1 * y_max, 1e-6);
  const cv::Scalar blue(200, 80, 0), green(60, 160, 0), grey(150, 150, 150);
  for (int k = 0; k < 20; k += 2)  // dashed: a random ranking keeps the mean error at every fraction
    cv::line(axes.image, axes.At(k / 20.0, plot.random, y_max), axes.At((k + 1) / 20.0, plot.random, y_max), grey, 2);
  Polyline(axes, plot.fractions, plot.optimal, y_max, green);
  Polyline(axes, plot.fractions, plot.curve, y_max, blue);
  axes.Labels("kept fraction (most confident first)", "mean error of the kept voxels", 1e3 * y_max, "{:.1f} mm");
  axes.Text("1", {axes.area.x + axes.area.width - 5, axes.area.y + axes.area.height + 25});
  // Bottom right: the curves start low on the left and meet the random line at the top right.
  const int dy = static_cast<int>(30 * axes.font + 8);
  const int x = axes.area.x + axes.area.width * 3 / 5, y = axes.area.y + axes.area.height - 3 * dy;
  axes.Text("confidence", {x, y}, blue);
  axes.Text("oracle", {x, y + dy}, green);
  axes.Text("random", {x, y + 2 * dy}, grey);
  return axes.image;
}

cv::Mat PlotLines(const std::vector<double>& x, const std::vector<PlotSeries>& series, const std::string& x_label,
                  const std::string& y_label, double y_max, int width) {
  Axes axes(width);
  const double x_max = x.empty() ? 1.0 : std::max(*std::max_element(x.begin(), x.end()), 1e-9);
  std::vector<double> fraction(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) fraction[i] = x[i] / x_max;
  const int dy = static_cast<int>(30 * axes.font + 8);
  for (std::size_t k = 0; k < series.size(); ++k) {
    Polyline(axes, fraction, series[k].y, y_max, series[k].colour);
    axes.Text(series[k].label, {axes.area.x + 15, axes.area.y + 25 + static_cast<int>(k) * dy}, series[k].colour);
  }
  axes.Labels(x_label, y_label, y_max, "{:.2f}");
  axes.Text(fmt::format("{:.0f}", x_max), {axes.area.x + axes.area.width - 15, axes.area.y + axes.area.height + 25});
  return axes.image;
}

cv::Mat PlotConfidenceHistogram(const std::vector<float>& confidence, float lo, float hi, int bins, int width) {
  Axes axes(width);
  std::vector<std::size_t> count(std::max(bins, 1), 0);
  for (float c : confidence) {
    if (std::isnan(c)) continue;
    const int b = static_cast<int>(std::floor((c - lo) / std::max(hi - lo, 1e-12f) * count.size()));
    ++count[std::clamp<int>(b, 0, static_cast<int>(count.size()) - 1)];
  }
  const double y_max = std::max<double>(1, 1.1 * *std::max_element(count.begin(), count.end()));
  for (std::size_t b = 0; b < count.size(); ++b) {
    if (count[b] == 0) continue;
    const Rgb rgb = Vibgyor(lo + (hi - lo) * (b + 0.5f) / count.size(), lo, hi);
    const cv::Point top = axes.At(double(b) / count.size(), static_cast<double>(count[b]), y_max);
    const cv::Point bottom = axes.At(double(b + 1) / count.size(), 0, y_max);
    cv::rectangle(axes.image, {top.x + 1, top.y}, {bottom.x - 1, bottom.y - 1}, cv::Scalar(rgb[2], rgb[1], rgb[0]), cv::FILLED);
  }
  axes.Labels("confidence", "surface voxels", y_max, "{:.0f}");
  axes.Text(fmt::format("{:.2f}", lo), {axes.area.x - 10, axes.area.y + axes.area.height + 25});
  axes.Text(fmt::format("{:.2f}", hi), {axes.area.x + axes.area.width - 25, axes.area.y + axes.area.height + 25});
  return axes.image;
}

}  // namespace confmap
