#include "confmap/stereo/confidence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"
#include "confmap/core/simd.h"
#include "confmap/stereo/features.h"

namespace confmap {

const std::vector<std::pair<ConfidenceMode, std::string>>& EnumNames<ConfidenceMode>::Get() {
  static const std::vector<std::pair<ConfidenceMode, std::string>> names = {
      {ConfidenceMode::kCosine, "cosine"},
      {ConfidenceMode::kCosineTimesLr, "cosine_x_lr"},
      {ConfidenceMode::kLr, "lr"},
      {ConfidenceMode::kAgreement, "agreement"},
      {ConfidenceMode::kCombined, "combined"},
  };
  return names;
}

bool NeedsRightDisparity(ConfidenceMode mode) {
  return mode == ConfidenceMode::kCosineTimesLr || mode == ConfidenceMode::kLr || mode == ConfidenceMode::kCombined;
}

bool NeedsFeatures(const ConfidenceOptions& o) {
  return o.mode == ConfidenceMode::kCosine || o.mode == ConfidenceMode::kCosineTimesLr ||
         (o.mode == ConfidenceMode::kCombined && o.cosine_exponent > 0);
}

void ValidateConfidenceOptions(const ConfidenceOptions& o) {
  if (!(o.lr_scale > 0)) Fail("confidence.lr_scale: expected a positive number, got {}", o.lr_scale);
  if (!(o.agreement_tolerance > 0)) Fail("confidence.agreement_tolerance: expected a positive number, got {}", o.agreement_tolerance);
  if (o.agreement_radius < 1 || o.agreement_radius > 50)
    Fail("confidence.agreement_radius: expected 1 to 50 pixels, got {}", o.agreement_radius);
  if (o.agreement_line_radius < 1 || o.agreement_line_radius > 200)
    Fail("confidence.agreement_line_radius: expected 1 to 200 pixels, got {}", o.agreement_line_radius);
  if (!(o.square_agreement_exponent >= 0 && o.square_agreement_exponent <= 10))
    Fail("confidence.square_agreement_exponent: expected 0 to 10, got {}", o.square_agreement_exponent);
  if (!(o.cosine_exponent >= 0 && o.cosine_exponent <= 10))
    Fail("confidence.cosine_exponent: expected 0 to 10, got {}", o.cosine_exponent);
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// One bilinear sample: up to four taps with weights.
struct Taps {
  const float* p[4];
  float w[4];
};

// Cosine of two interpolated feature vectors; NL/NR taps are used on each side. The channel loop
// is a plain reduction over contiguous floats, so it vectorises (see CMakeLists: -fopenmp-simd).
template <int NL, int NR>
inline float Cosine(const Taps& l, const Taps& r, int channels) {
  float dot = 0, nl = 0, nr = 0;
#pragma omp simd reduction(+ : dot, nl, nr)
  for (int c = 0; c < channels; ++c) {
    float a = l.w[0] * l.p[0][c];
    for (int k = 1; k < NL; ++k) a += l.w[k] * l.p[k][c];
    float b = r.w[0] * r.p[0][c];
    for (int k = 1; k < NR; ++k) b += r.w[k] * r.p[k][c];
    dot += a * b;
    nl += a * a;
    nr += b * b;
  }
  const float denom = nl * nr;
  if (!(denom > 1e-20f)) return 0.0f;
  return std::clamp(dot / std::sqrt(denom), 0.0f, 1.0f);
}

// Bilinear taps of `map` at feature coordinates (u, v), clamped to the map.
inline Taps Bilinear(const FeatureMap& map, float u, float v) {
  const int w = map.Width(), h = map.Height();
  u = std::clamp(u, 0.0f, static_cast<float>(w - 1));
  v = std::clamp(v, 0.0f, static_cast<float>(h - 1));
  const int j = std::min(static_cast<int>(u), std::max(w - 2, 0));
  const int i = std::min(static_cast<int>(v), std::max(h - 2, 0));
  const int j1 = std::min(j + 1, w - 1), i1 = std::min(i + 1, h - 1);
  const float a = u - j, b = v - i;
  return {{map.Pixel(i, j), map.Pixel(i, j1), map.Pixel(i1, j), map.Pixel(i1, j1)},
          {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b}};
}

// The cosine of feature rows computed on demand (FeatureMap::rows, stride 1), from planar rows:
// kLanes neighbouring left pixels at a time. The lanes whose right matches lie within kTaps
// columns of one another share one pass of contiguous loads per channel, rather than a gather per
// pixel: over a surface one pass takes all of them, across a depth edge one pass takes each side.
constexpr int kLanes = 16, kTaps = 4;
constexpr int kPasses = 3;            // per group; lanes left after these (scattered outliers) go one at a time
constexpr int kPad = kLanes + kTaps;  // zero columns after each left plane and either side of each right plane

// Lane i's right feature is Σ_t w[t][i] · right[c·right_plane + i + t]; left[c·left_plane + i] is its own.
CONFMAP_ROW_KERNEL void GroupCosines(const float* __restrict left, const float* __restrict right, int left_plane,
                                     int right_plane, int channels, const float (&w)[kTaps][kLanes],
                                     float (&dot_out)[kLanes], float (&nl_out)[kLanes], float (&nr_out)[kLanes]) {
  float w0[kLanes], w1[kLanes], w2[kLanes], w3[kLanes], dot[kLanes], nl[kLanes], nr[kLanes];
  for (int i = 0; i < kLanes; ++i) {
    w0[i] = w[0][i], w1[i] = w[1][i], w2[i] = w[2][i], w3[i] = w[3][i];
    dot[i] = nl[i] = nr[i] = 0.0f;
  }
  for (int c = 0; c < channels; ++c) {
    const float* l = left + static_cast<std::size_t>(c) * left_plane;
    const float* r = right + static_cast<std::size_t>(c) * right_plane;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) {
      const float b = w0[i] * r[i] + w1[i] * r[i + 1] + w2[i] * r[i + 2] + w3[i] * r[i + 3];
      dot[i] += l[i] * b;
      nl[i] += l[i] * l[i];
      nr[i] += b * b;
    }
  }
  for (int i = 0; i < kLanes; ++i) dot_out[i] = dot[i], nl_out[i] = nl[i], nr_out[i] = nr[i];
}

inline float FinishCosine(float dot, float nl, float nr) {
  const float denom = nl * nr;
  if (!(denom > 1e-20f)) return 0.0f;
  return std::clamp(dot / std::sqrt(denom), 0.0f, 1.0f);
}

// One row: `left` holds planes of width + kPad floats, `right` planes of width + 2·kPad with the
// row at kPad; the pads are zero.
void PlanarCosineRow(const float* left, const float* right, int channels, int width, const float* d, float* out) {
  const int left_plane = width + kPad, right_plane = width + 2 * kPad;
  const int last = std::max(width - 2, 0);
  for (int x0 = 0; x0 < width; x0 += kLanes) {
    const int n = std::min(kLanes, width - x0);
    int offset[kLanes];
    float a[kLanes];
    bool pending[kLanes] = {};  // valid and not yet computed
    int remaining = 0;
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      const float xr = x - d[x];
      out[x] = kNaN;
      if (!(xr >= 0.0f && xr <= static_cast<float>(width - 1))) continue;  // also NaN
      const int j = std::min(static_cast<int>(xr), last);
      a[i] = xr - j;
      offset[i] = j - x;
      pending[i] = true;
      ++remaining;
    }
    for (int pass = 0; pass < kPasses && remaining > 1; ++pass) {
      int lo = width;
      for (int i = 0; i < n; ++i)
        if (pending[i]) lo = std::min(lo, offset[i]);
      float w[kTaps][kLanes] = {};
      bool taken[kLanes] = {};
      for (int i = 0; i < n; ++i) {
        if (!pending[i] || offset[i] - lo > kTaps - 2) continue;
        w[offset[i] - lo][i] = 1.0f - a[i];
        w[offset[i] - lo + 1][i] = a[i];
        taken[i] = true;
      }
      float dot[kLanes], nl[kLanes], nr[kLanes];
      GroupCosines(left + x0, right + kPad + x0 + lo, left_plane, right_plane, channels, w, dot, nl, nr);
      for (int i = 0; i < n; ++i) {
        if (!taken[i]) continue;
        out[x0 + i] = FinishCosine(dot[i], nl[i], nr[i]);
        pending[i] = false;
        --remaining;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!pending[i]) continue;
      const int x = x0 + i, j = x + offset[i];
      float dot = 0, nl = 0, nr = 0;
      for (int c = 0; c < channels; ++c) {
        const float l = left[static_cast<std::size_t>(c) * left_plane + x];
        const float* r = right + static_cast<std::size_t>(c) * right_plane + kPad + j;
        const float b = (1.0f - a[i]) * r[0] + a[i] * r[1];
        dot += l * b;
        nl += l * l;
        nr += b * b;
      }
      out[x] = FinishCosine(dot, nl, nr);
    }
  }
}

cv::Mat CosineOfFeatureRows(const cv::Mat& disparity, const FeatureRows& left, const FeatureRows& right, int threads) {
  const int width = disparity.cols, height = disparity.rows, channels = left.channels();
  if (left.stride() != 1 || right.stride() != 1 || left.width() != width || right.width() != width ||
      left.height() != height || right.height() != height || right.channels() != channels)
    Fail("confidence: feature rows ({}x{} and {}x{}, stride {} / {}) do not match the {}x{} disparity at stride 1",
         left.width(), left.height(), right.width(), right.height(), left.stride(), right.stride(), width, height);
  cv::Mat out(disparity.size(), CV_32F);
  const int workers = std::min(ResolveThreadCount(threads), height);
  // Each worker takes every workers-th row and keeps its two planar rows (about 0.4 MB at the
  // defaults) in cache from building to use.
  ParallelFor(workers, workers, [&](std::size_t worker) {
    std::vector<float> l(static_cast<std::size_t>(channels) * (width + kPad), 0.0f);  // the pads stay 0
    std::vector<float> r(static_cast<std::size_t>(channels) * (width + 2 * kPad), 0.0f);
    for (int y = static_cast<int>(worker); y < height; y += workers) {
      left.PlanarRow(y, l.data(), width + kPad);
      right.PlanarRow(y, r.data() + kPad, width + 2 * kPad);
      PlanarCosineRow(l.data(), r.data(), channels, width, disparity.ptr<float>(y), out.ptr<float>(y));
    }
  });
  return out;
}

}  // namespace

cv::Mat CosineConfidence(const cv::Mat& disparity, const FeatureMap& left, const FeatureMap& right, int threads) {
  if (disparity.empty() || disparity.type() != CV_32F) Fail("confidence: expected a CV_32F disparity map");
  if (left.Empty() || right.Empty()) Fail("confidence: the matcher returned no feature maps");
  if ((left.rows != nullptr) != (right.rows != nullptr))
    Fail("confidence: one feature map is materialised and the other computed on demand");
  if (left.rows != nullptr) return CosineOfFeatureRows(disparity, *left.rows, *right.rows, threads);
  if (left.channels != right.channels || left.stride != right.stride || left.data.size() != right.data.size())
    Fail("confidence: left and right feature maps differ (channels {} / {}, stride {} / {}, size {}x{} / {}x{})",
         left.channels, right.channels, left.stride, right.stride, left.Width(), left.Height(), right.Width(),
         right.Height());
  const int s = left.stride, width = disparity.cols, height = disparity.rows;
  if (left.Width() < (width + s - 1) / s || left.Height() < (height + s - 1) / s)
    Fail("confidence: feature maps ({}x{} at stride {}) do not cover the {}x{} image", left.Width(), left.Height(), s,
         width, height);
  const int channels = left.channels;
  const float inv_s = 1.0f / s;

  cv::Mat out(disparity.size(), CV_32F);
  ParallelFor(height, threads, [&](std::size_t row) {
    const int y = static_cast<int>(row);
    const float* d = disparity.ptr<float>(y);
    float* c = out.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const float xr = x - d[x];
      if (!(xr >= 0.0f && xr <= static_cast<float>(width - 1))) {  // also catches NaN
        c[x] = kNaN;
        continue;
      }
      if (s == 1) {
        // Left taps fall on one feature pixel, right taps on one row: 1 + 2 taps.
        const int j = std::min(static_cast<int>(xr), width - 2 < 0 ? 0 : width - 2);
        const int j1 = std::min(j + 1, width - 1);
        const float a = xr - j;
        const Taps l{{left.Pixel(y, x)}, {1.0f}};
        const Taps r{{right.Pixel(y, j), right.Pixel(y, j1)}, {1.0f - a, a}};
        c[x] = Cosine<1, 2>(l, r, channels);
      } else {
        const Taps l = Bilinear(left, x * inv_s, y * inv_s);
        const Taps r = Bilinear(right, xr * inv_s, y * inv_s);
        c[x] = Cosine<4, 4>(l, r, channels);
      }
    }
  });
  return out;
}

cv::Mat LeftRightConsistency(const cv::Mat& disparity, const cv::Mat& disparity_right, float scale, int threads) {
  if (disparity.type() != CV_32F || disparity_right.type() != CV_32F || disparity.size() != disparity_right.size())
    Fail("confidence: left-right consistency needs left and right CV_32F disparities of one size");
  if (!(scale > 0)) Fail("confidence.lr_scale: expected a positive number, got {}", scale);
  const float inv = 1.0f / scale;
  cv::Mat out(disparity.size(), CV_32F);
  ParallelFor(disparity.rows, threads, [&](std::size_t row) {
    const int y = static_cast<int>(row);
    const float* dl = disparity.ptr<float>(y);
    const float* dr = disparity_right.ptr<float>(y);
    float* c = out.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const float xr = x - dl[x];
      if (!(xr >= 0.0f && xr <= disparity.cols - 1.0f)) {
        c[x] = kNaN;
        continue;
      }
      const float other = dr[static_cast<int>(std::lround(xr))];
      c[x] = std::isnan(other) ? 0.0f : std::exp(-std::abs(dl[x] - other) * inv);
    }
  });
  return out;
}

namespace {

// a[x] = how many of the window's neighbours of row y agree with centre[x]; `padded` holds the
// disparity with radius_y rows and radius_x columns of NaN around it.
CONFMAP_ROW_KERNEL void CountAgreeing(const cv::Mat& padded, int y, int radius_x, int radius_y, float tolerance,
                                      int width, const float* __restrict centre, float* __restrict a) {
  for (int x = 0; x < width; ++x) a[x] = 0.0f;
  for (int yy = y - radius_y; yy <= y + radius_y; ++yy) {
    const float* r = padded.ptr<float>(yy + radius_y) + radius_x;
    for (int dx = -radius_x; dx <= radius_x; ++dx) {
      const float* __restrict q = r + dx;
      for (int x = 0; x < width; ++x) a[x] += std::abs(q[x] - centre[x]) <= tolerance ? 1.0f : 0.0f;  // NaN: false
    }
  }
}

}  // namespace

cv::Mat DisparityAgreement(const cv::Mat& disparity, int radius_x, int radius_y, float tolerance, int threads) {
  if (disparity.empty() || disparity.type() != CV_32F) Fail("confidence: expected a CV_32F disparity map");
  if (radius_x < 0 || radius_y < 0) Fail("confidence: agreement radii must not be negative");
  const int width = disparity.cols, height = disparity.rows;
  // Padded with NaN, which agrees with nothing, so that every window offset is one pass over a
  // whole row (vectorised) and the borders need no test; the share counts in-image pixels only.
  cv::Mat padded;
  cv::copyMakeBorder(disparity, padded, radius_y, radius_y, radius_x, radius_x, cv::BORDER_CONSTANT, cv::Scalar(kNaN));
  cv::Mat out(disparity.size(), CV_32F);
  ParallelFor(height, threads, [&](std::size_t row) {
    const int y = static_cast<int>(row);
    const int y0 = std::max(0, y - radius_y), y1 = std::min(height - 1, y + radius_y);
    const float* centre = disparity.ptr<float>(y);
    float* a = out.ptr<float>(y);
    CountAgreeing(padded, y, radius_x, radius_y, tolerance, width, centre, a);
    for (int x = 0; x < width; ++x) {
      const int x0 = std::max(0, x - radius_x), x1 = std::min(width - 1, x + radius_x);
      a[x] = std::isnan(centre[x]) ? kNaN : a[x] / static_cast<float>((y1 - y0 + 1) * (x1 - x0 + 1));
    }
  });
  return out;
}

cv::Mat AgreementConfidence(const cv::Mat& disparity, const ConfidenceOptions& o, int threads) {
  ValidateConfidenceOptions(o);
  const int r = o.agreement_line_radius;
  const cv::Mat row = DisparityAgreement(disparity, r, 0, o.agreement_tolerance, threads);
  const cv::Mat column = DisparityAgreement(disparity, 0, r, o.agreement_tolerance, threads);
  const cv::Mat square =
      DisparityAgreement(disparity, o.agreement_radius, o.agreement_radius, o.agreement_tolerance, threads);
  cv::Mat out(disparity.size(), CV_32F);
  cv::Mat square_weight;
  cv::pow(square, o.square_agreement_exponent, square_weight);  // vectorised; NaN stays NaN
  ParallelFor(disparity.rows, threads, [&](std::size_t r) {
    const int y = static_cast<int>(r);
    const float *d = disparity.ptr<float>(y), *a = row.ptr<float>(y), *b = column.ptr<float>(y),
                *c = square_weight.ptr<float>(y);
    float* out_row = out.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const float xr = x - d[x];
      out_row[x] = xr >= 0.0f ? std::max(a[x], b[x]) * c[x] : kNaN;  // NaN d fails the test too
    }
  });
  return out;
}

cv::Mat ComputeConfidence(const StereoMatch& match, const ConfidenceOptions& options, int threads) {
  ValidateConfidenceOptions(options);
  if (NeedsRightDisparity(options.mode) && match.disparity_right.empty())
    Fail("confidence.mode: '{}' needs the right view's disparity, which this matcher did not compute",
         EnumToString(options.mode));
  switch (options.mode) {
    case ConfidenceMode::kCosine:
      return CosineConfidence(match.disparity, match.left_features, match.right_features, threads);
    case ConfidenceMode::kLr:
      return LeftRightConsistency(match.disparity, match.disparity_right, options.lr_scale, threads);
    case ConfidenceMode::kCosineTimesLr: {
      cv::Mat cosine = CosineConfidence(match.disparity, match.left_features, match.right_features, threads);
      const cv::Mat lr = LeftRightConsistency(match.disparity, match.disparity_right, options.lr_scale, threads);
      cosine = cosine.mul(lr);  // NaN stays NaN
      return cosine;
    }
    case ConfidenceMode::kAgreement:
      return AgreementConfidence(match.disparity, options, threads);
    case ConfidenceMode::kCombined: {
      cv::Mat out = AgreementConfidence(match.disparity, options, threads);
      out = out.mul(LeftRightConsistency(match.disparity, match.disparity_right, options.lr_scale, threads));
      if (options.cosine_exponent > 0) {
        cv::Mat cosine = CosineConfidence(match.disparity, match.left_features, match.right_features, threads);
        cv::pow(cosine, options.cosine_exponent, cosine);  // NaN stays NaN
        out = out.mul(cosine);
      }
      return out;
    }
  }
  throw Error("internal: unknown confidence mode");
}

}  // namespace confmap
