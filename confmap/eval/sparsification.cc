#include "confmap/eval/sparsification.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "confmap/core/error.h"

namespace confmap {

std::vector<double> SparsificationCurve(const std::vector<float>& error, const std::vector<float>& score, int steps) {
  if (error.size() != score.size())
    Fail("sparsification: {} errors but {} scores", error.size(), score.size());
  if (error.empty()) Fail("sparsification: no samples");
  if (steps < 1) Fail("sparsification: steps must be positive, got {}", steps);
  const std::size_t n = error.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });

  // Cumulative error with every sample of a tie group carrying the group's mean error: then the
  // sum over any prefix is what averaging over all orders within the tie would give.
  std::vector<double> cumulative(n + 1, 0.0);
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && score[order[end]] == score[order[begin]]) ++end;
    double sum = 0;
    for (std::size_t i = begin; i < end; ++i) sum += error[order[i]];
    const double mean = sum / static_cast<double>(end - begin);
    for (std::size_t i = begin; i < end; ++i) cumulative[i + 1] = cumulative[i] + mean;
    begin = end;
  }
  std::vector<double> curve(steps);
  for (int k = 1; k <= steps; ++k) {
    const std::size_t kept = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(double(n) * k / steps)));
    curve[k - 1] = cumulative[kept] / static_cast<double>(kept);
  }
  return curve;
}

Sparsification ComputeSparsification(const std::vector<float>& error, const std::vector<float>& confidence,
                                     int steps) {
  std::vector<float> score(confidence.size());
  for (std::size_t i = 0; i < confidence.size(); ++i)
    score[i] = std::isnan(confidence[i]) ? -std::numeric_limits<float>::infinity() : confidence[i];
  Sparsification out;
  out.curve = SparsificationCurve(error, score, steps);
  out.auc = std::accumulate(out.curve.begin(), out.curve.end(), 0.0) / steps;
  std::vector<float> oracle(error.size());
  for (std::size_t i = 0; i < error.size(); ++i) oracle[i] = -error[i];
  out.curve_optimal = SparsificationCurve(error, oracle, steps);
  out.auc_optimal = std::accumulate(out.curve_optimal.begin(), out.curve_optimal.end(), 0.0) / steps;
  out.auc_random = std::accumulate(error.begin(), error.end(), 0.0) / static_cast<double>(error.size());
  return out;
}

double TrapezoidArea(const std::vector<double>& curve) {
  if (curve.empty()) Fail("sparsification: no curve to integrate");
  const double dx = 1.0 / static_cast<double>(curve.size());
  double area = 0;
  for (std::size_t i = 1; i < curve.size(); ++i) area += 0.5 * (curve[i - 1] + curve[i]) * dx;
  return area;
}

double OptimalBinaryArea(double bad_rate) {
  if (bad_rate <= 0) return 0;
  if (bad_rate >= 1) return 1;  // the limit of (1 − b)·ln(1 − b) is 0
  return bad_rate + (1 - bad_rate) * std::log(1 - bad_rate);
}

}  // namespace confmap
