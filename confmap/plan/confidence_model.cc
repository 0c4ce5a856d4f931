#include "confmap/plan/confidence_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "confmap/core/error.h"

namespace confmap {
namespace {

int RangeCell(float range) {
  return std::clamp(static_cast<int>(range / StereoConfidenceModel::kRangeCell), 0,
                    StereoConfidenceModel::kRangeCells - 1);
}
int IncidenceCell(float cos_incidence) {
  return std::clamp(static_cast<int>(cos_incidence * StereoConfidenceModel::kIncidenceCells), 0,
                    StereoConfidenceModel::kIncidenceCells - 1);
}

}  // namespace

void ForEachSurfacePixel(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera,
                         const std::function<void(float range, float cos_incidence, float confidence)>& visit) {
  if (depth.empty() || confidence.empty()) return;
  if (depth.type() != CV_32F || confidence.type() != CV_32F || depth.size() != confidence.size())
    Fail("confidence model: depth and confidence must be CV_32F images of one size, got types {} and {}, {}x{} and {}x{}",
         depth.type(), confidence.type(), depth.cols, depth.rows, confidence.cols, confidence.rows);
  constexpr int kStride = 4, kStep = 3;
  auto point = [&](int u, int v, Eigen::Vector3f& p) {
    const float z = depth.at<float>(v, u);
    if (!(z > 0) || !std::isfinite(z)) return false;
    p = camera.Backproject(u, v, z).cast<float>();
    return true;
  };
  for (int v = kStep; v < depth.rows - kStep; v += kStride)
    for (int u = kStep; u < depth.cols - kStep; u += kStride) {
      const float c = confidence.at<float>(v, u);
      Eigen::Vector3f p, left, right, up, down;
      if (!std::isfinite(c) || !point(u, v, p) || !point(u - kStep, v, left) || !point(u + kStep, v, right) ||
          !point(u, v - kStep, up) || !point(u, v + kStep, down))
        continue;
      const float edge = 0.1f * p.z();
      if (std::abs(left.z() - right.z()) > edge || std::abs(up.z() - down.z()) > edge) continue;
      const Eigen::Vector3f n = (right - left).cross(down - up);
      if (n.squaredNorm() <= 0) continue;
      const float range = p.norm();
      visit(range, std::abs(n.normalized().dot(p / range)), c);
    }
}

float StereoConfidenceModel::Prior(float range, float cos_incidence) const {
  const float fall = std::clamp((range - near_range) / std::max(far_range - near_range, 1e-6f), 0.0f, 1.0f);
  return best * (1.0f - fall) * std::clamp(cos_incidence, 0.0f, 1.0f);
}

float StereoConfidenceModel::Predict(float range, float cos_incidence) const {
  const int cell = RangeCell(range) * kIncidenceCells + IncidenceCell(cos_incidence);
  return static_cast<float>((sum_[cell] + prior_pixels * Prior(range, cos_incidence)) / (count_[cell] + prior_pixels));
}

void StereoConfidenceModel::FitBest(const TsdfLayer& tsdf, float min_weight) {
  const float band = tsdf.geometry().voxel_size();
  std::vector<float> confidence;
  for (const BlockIndex& index : tsdf.SortedIndices())
    for (const TsdfVoxel& v : *tsdf.Find(index))
      if (v.weight >= min_weight && !v.free_space && std::abs(v.distance) < band) confidence.push_back(v.confidence);
  if (confidence.size() < 10) return;  // too little map to learn from: keep the default
  const auto k = static_cast<std::ptrdiff_t>(0.9 * (confidence.size() - 1));
  std::nth_element(confidence.begin(), confidence.begin() + k, confidence.end());
  best = std::clamp(confidence[k], 0.05f, 1.0f);
}

void StereoConfidenceModel::Observe(const cv::Mat& depth, const cv::Mat& confidence, const PinholeCamera& camera) {
  ForEachSurfacePixel(depth, confidence, camera, [&](float range, float cos_incidence, float c) {
    const int cell = RangeCell(range) * kIncidenceCells + IncidenceCell(cos_incidence);
    sum_[cell] += c;
    count_[cell] += 1;
  });
}

float StereoConfidenceModel::cell_mean(int r, int i) const {
  const int cell = r * kIncidenceCells + i;
  return count_[cell] > 0 ? static_cast<float>(sum_[cell] / count_[cell]) : NAN;
}

double StereoConfidenceModel::pixels() const { return std::accumulate(count_.begin(), count_.end(), 0.0); }

}  // namespace confmap
