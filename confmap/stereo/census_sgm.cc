#include "confmap/stereo/census_sgm.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"
#include "confmap/core/simd.h"

namespace confmap {

namespace {

constexpr int kRadiusX = CensusSgm::kCensusWidth / 2, kRadiusY = CensusSgm::kCensusHeight / 2;
constexpr int kCensusBits = CensusSgm::kCensusWidth * CensusSgm::kCensusHeight - 1;
constexpr int16_t kSentinel = 0x3fff;  // above any path cost, so d − 1 < 0 and d + 1 = D never win
// Hirschmüller's intensity-adaptive jump penalty: P2 · k / (k + |ΔI|) between neighbours whose
// grey levels differ by ΔI, at least P1 + 1. Depth edges mostly sit on intensity edges, so jumps are
// cheaper there.
constexpr int kAdaptiveP2Levels = 20;

}  // namespace

namespace census_internal {

// One sweep's path state: for the three paths that come from the previous row (from the column
// before, the same column and the column after) their costs along that row and the one being
// written, and the horizontal path's costs at the previous pixel. Every cost vector has a sentinel
// on either side (stride D + 2); the rows have a column of zeros on either side, where paths start.
struct SweepState {
  int width, disparities, stride;
  std::vector<int16_t> previous[3], current[3], previous_min[3], current_min[3];
  std::vector<int16_t> horizontal[2];
  std::vector<int16_t> row_sum;  // the final sums of a row this sweep completes, W × D
  std::vector<uint8_t> cost_row;  // the matching costs of the row being swept, W × D
  std::vector<int16_t> right_cost, right_d;  // the right view's winners along that row
  const uint8_t* grey = nullptr;           // this row of the left image
  const uint8_t* grey_previous = nullptr;  // the row the vertical paths come from
  const int16_t* jump_penalty = nullptr;   // P2 by |ΔI|, 256 entries

  SweepState(int w, int d)
      : width(w), disparities(d), stride(d + 2), row_sum(static_cast<std::size_t>(w) * d), cost_row(static_cast<std::size_t>(w) * d), right_cost(w), right_d(w) {
    const std::size_t n = static_cast<std::size_t>(w + 2) * stride;
    for (int j = 0; j < 3; ++j) {
      previous[j].resize(n), current[j].resize(n);
      previous_min[j].resize(w + 2), current_min[j].resize(w + 2);
    }
    horizontal[0].resize(stride), horizontal[1].resize(stride);
    Reset();
  }
  // Back to the state before the first row, in the buffers the last frame used: a frame allocates
  // nothing.
  void Reset() {
    for (int j = 0; j < 3; ++j) {
      Blank(previous[j]), Blank(current[j]);
      std::fill(previous_min[j].begin(), previous_min[j].end(), 0);
      std::fill(current_min[j].begin(), current_min[j].end(), 0);
    }
    Blank(horizontal[0]), Blank(horizontal[1]);
  }
  void Blank(std::vector<int16_t>& v) const {
    std::fill(v.begin(), v.end(), 0);
    for (std::size_t i = 0; i < v.size(); i += stride) v[i] = v[i + stride - 1] = kSentinel;
  }
  void NextRow() {
    for (int j = 0; j < 3; ++j) {
      previous[j].swap(current[j]);
      previous_min[j].swap(current_min[j]);
    }
  }
};

}  // namespace census_internal

namespace {

using census_internal::SweepState;

// One image row of census words. The comparisons are gathered eight at a time into byte planes,
// 64 pixels a vector instruction, and the planes are then packed into each pixel's word: the bits'
// order differs from the window's, but is the same for both images, and a Hamming distance does not
// depend on it. `planes` holds 8 × W bytes.
CONFMAP_INLINE void CensusRowBody(const cv::Mat& padded, int y, int width, uint8_t* __restrict planes,
                                  uint64_t* __restrict out) {
  const uint8_t* __restrict centre = padded.ptr<uint8_t>(y + kRadiusY) + kRadiusX;
  std::fill(planes, planes + 8 * static_cast<std::size_t>(width), uint8_t{0});
  int k = 0;
  for (int dy = -kRadiusY; dy <= kRadiusY; ++dy)
    for (int dx = -kRadiusX; dx <= kRadiusX; ++dx) {
      if (dy == 0 && dx == 0) continue;
      const uint8_t* __restrict p = padded.ptr<uint8_t>(y + kRadiusY + dy) + kRadiusX + dx;
      uint8_t* __restrict plane = planes + static_cast<std::size_t>(k / 8) * width;
      CONFMAP_IVDEP
      for (int x = 0; x < width; ++x) plane[x] = static_cast<uint8_t>((plane[x] << 1) | (p[x] < centre[x] ? 1 : 0));
      ++k;
    }
  CONFMAP_IVDEP
  for (int x = 0; x < width; ++x) {
    uint64_t word = 0;
    for (int b = 0; b < 8; ++b) word |= static_cast<uint64_t>(planes[static_cast<std::size_t>(b) * width + x]) << (8 * b);
    out[x] = word;
  }
}
CONFMAP_ROW_KERNEL void CensusRowPortable(const cv::Mat& padded, int y, int width, uint8_t* planes, uint64_t* out) {
  CensusRowBody(padded, y, width, planes, out);
}
#ifdef CONFMAP_HAS_AVX512_KERNELS
CONFMAP_AVX512_KERNEL void CensusRowAvx512(const cv::Mat& padded, int y, int width, uint8_t* planes, uint64_t* out) {
  CensusRowBody(padded, y, width, planes, out);
}
#endif

// Each pixel's word has one bit per neighbour in the 9×7 window: whether it is darker than the pixel.
void CensusTransform(const cv::Mat& grey, int threads, std::vector<uint64_t>& out) {
  cv::Mat padded;
  cv::copyMakeBorder(grey, padded, kRadiusY, kRadiusY, kRadiusX, kRadiusX, cv::BORDER_REPLICATE);
  const int width = grey.cols;
  out.resize(static_cast<std::size_t>(grey.rows) * width);
  const bool avx512 = CpuHasAvx512Kernels();
  ParallelFor(grey.rows, threads, [&](std::size_t row) {
    thread_local std::vector<uint8_t> planes;
    planes.resize(8 * static_cast<std::size_t>(width));
    uint64_t* o = out.data() + row * width;
#ifdef CONFMAP_HAS_AVX512_KERNELS
    if (avx512) return CensusRowAvx512(padded, static_cast<int>(row), width, planes.data(), o);
#endif
    (void)avx512;
    CensusRowPortable(padded, static_cast<int>(row), width, planes.data(), o);
  });
}

// Horizontal Sobel response clipped to ±kGradientCap and offset to 0..2·kGradientCap, as OpenCV's
// SGBM prefilters its input.
constexpr int kGradientCap = 31;
cv::Mat ClippedGradient(const cv::Mat& grey) {
  cv::Mat sobel, out;
  cv::Sobel(grey, sobel, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  sobel = cv::max(cv::min(sobel, kGradientCap), -kGradientCap);
  sobel.convertTo(out, CV_8U, 1, kGradientCap);
  return out;
}

// The matching cost of left pixel x against right pixel x − d: the Hamming distance of their
// census words plus the absolute difference of their clipped gradients. The gradient term gives
// the cost the slope that census, a count of flipped bits, lacks between whole pixels. A match
// outside the right image costs what a random one's census does, half the bits: charged every
// bit, it would lose to any wrong match inside, and the left edge would fill with them.
// The right rows are stored back to front, so that right pixel x − d is element W − 1 − x + d:
// forwards in d, which vectorises (popcounts too, where the CPU has AVX-512's).
CONFMAP_INLINE void CostRowBody(const uint64_t* __restrict left, const uint64_t* __restrict right_reversed,
                                const uint8_t* __restrict left_gradient, const uint8_t* __restrict right_gradient_reversed,
                                int width, int disparities, uint8_t* __restrict cost) {
  for (int x = 0; x < width; ++x, cost += disparities) {
    const int last = std::min(disparities - 1, x);
    const uint64_t census = left[x];
    const uint8_t g = left_gradient[x];
    const uint64_t* __restrict rc = right_reversed + (width - 1 - x);
    const uint8_t* __restrict rg = right_gradient_reversed + (width - 1 - x);
    for (int d = 0; d <= last; ++d) {
      const uint8_t diff = g > rg[d] ? static_cast<uint8_t>(g - rg[d]) : static_cast<uint8_t>(rg[d] - g);
      cost[d] = static_cast<uint8_t>(__builtin_popcountll(census ^ rc[d]) + diff);
    }
    for (int d = last + 1; d < disparities; ++d) cost[d] = kCensusBits / 2;
  }
}

CONFMAP_ROW_KERNEL void CostRowPortable(const uint64_t* left, const uint64_t* right_reversed, const uint8_t* left_gradient,
                                        const uint8_t* right_gradient_reversed, int width, int disparities,
                                        uint8_t* cost) {
  CostRowBody(left, right_reversed, left_gradient, right_gradient_reversed, width, disparities, cost);
}

#ifdef CONFMAP_HAS_AVX512_KERNELS
// AVX-512's vector popcount counts 8 census words an instruction.
CONFMAP_AVX512_KERNEL void CostRowAvx512(
    const uint64_t* left, const uint64_t* right_reversed, const uint8_t* left_gradient,
    const uint8_t* right_gradient_reversed, int width, int disparities, uint8_t* cost) {
  CostRowBody(left, right_reversed, left_gradient, right_gradient_reversed, width, disparities, cost);
}
#endif

void CostRow(const uint64_t* left, const uint64_t* right_reversed, const uint8_t* left_gradient,
             const uint8_t* right_gradient_reversed, int width, int disparities, uint8_t* cost) {
#ifdef CONFMAP_HAS_AVX512_KERNELS
  if (CpuHasAvx512Kernels()) return CostRowAvx512(left, right_reversed, left_gradient, right_gradient_reversed, width, disparities, cost);
#endif
  CostRowPortable(left, right_reversed, left_gradient, right_gradient_reversed, width, disparities, cost);
}

CONFMAP_INLINE int16_t Min16(int16_t a, int16_t b) { return a < b ? a : b; }

// One path's recurrence at one disparity.
CONFMAP_INLINE int16_t PathCost(const int16_t* __restrict previous, int d, int16_t previous_min, int16_t p1,
                                int16_t p2, int16_t cost) {
  const int16_t step = static_cast<int16_t>(Min16(previous[d - 1], previous[d + 1]) + p1);
  const int16_t jump = static_cast<int16_t>(previous_min + p2);
  return static_cast<int16_t>(Min16(Min16(previous[d], jump), step) - previous_min + cost);
}

// The four paths of one pixel over all disparities: new costs, their minima, and their sum (plus
// the other sweep's, `in`, with kCombine). Restrict-qualified so the compiler can vectorise it.
template <bool kCombine>
CONFMAP_INLINE void PathStep(const uint8_t* __restrict cost, const int16_t* __restrict pa, const int16_t* __restrict pb,
                             const int16_t* __restrict pc, const int16_t* __restrict ph, int16_t ma, int16_t mb,
                             int16_t mc, int16_t mh, int16_t p1, int16_t p2a, int16_t p2b, int16_t p2c,
                             int16_t p2h, int16_t* __restrict na,
                             int16_t* __restrict nb, int16_t* __restrict nc, int16_t* __restrict nh,
                             const int16_t* __restrict in, int16_t* __restrict out, int disparities, int16_t& min_a,
                             int16_t& min_b, int16_t& min_c, int16_t& min_h) {
  int16_t lo_a = kSentinel, lo_b = kSentinel, lo_c = kSentinel, lo_h = kSentinel;
  CONFMAP_IVDEP
  for (int d = 0; d < disparities; ++d) {
    const int16_t cd = cost[d];
    const int16_t a = PathCost(pa, d, ma, p1, p2a, cd), b = PathCost(pb, d, mb, p1, p2b, cd);
    const int16_t e = PathCost(pc, d, mc, p1, p2c, cd), h = PathCost(ph, d, mh, p1, p2h, cd);
    na[d] = a;
    nb[d] = b;
    nc[d] = e;
    nh[d] = h;
    lo_a = Min16(lo_a, a);
    lo_b = Min16(lo_b, b);
    lo_c = Min16(lo_c, e);
    lo_h = Min16(lo_h, h);
    const int16_t sum = static_cast<int16_t>(a + b + e + h);
    out[d] = kCombine ? static_cast<int16_t>(sum + in[d]) : sum;
  }
  min_a = lo_a;
  min_b = lo_b;
  min_c = lo_c;
  min_h = lo_h;
}

// Aggregates one row along a sweep's four paths (Hirschmüller's recurrence,
// L(p, d) = C(p, d) + min(L(p − r, d), L(p − r, d ± 1) + P1, min L(p − r) + P2) − min L(p − r)),
// and either stores their sum (`other` null) or adds the other sweep's stored sum into row_sum.
template <bool kCombine>
CONFMAP_INLINE void SweepRowImpl(SweepState& s, const uint8_t* cost_row, int dx, int16_t p1, const int16_t* other,
                                 int16_t* store) {
  const int width = s.width, disparities = s.disparities, stride = s.stride;
  int16_t* h_prev = s.horizontal[0].data() + 1;
  int16_t* h_next = s.horizontal[1].data() + 1;
  std::fill(h_prev, h_prev + disparities, int16_t{0});
  int16_t h_min = 0;
  const int x_begin = dx > 0 ? 0 : width - 1;
  for (int i = 0, x = x_begin; i < width; ++i, x += dx) {
    const int xi = x + 1;  // index into the rows with their border columns
    const int16_t* pa = s.previous[0].data() + static_cast<std::size_t>(xi - 1) * stride + 1;
    const int16_t* pb = s.previous[1].data() + static_cast<std::size_t>(xi) * stride + 1;
    const int16_t* pc = s.previous[2].data() + static_cast<std::size_t>(xi + 1) * stride + 1;
    const int16_t ma = s.previous_min[0][xi - 1], mb = s.previous_min[1][xi], mc = s.previous_min[2][xi + 1];
    int16_t* na = s.current[0].data() + static_cast<std::size_t>(xi) * stride + 1;
    int16_t* nb = s.current[1].data() + static_cast<std::size_t>(xi) * stride + 1;
    int16_t* nc = s.current[2].data() + static_cast<std::size_t>(xi) * stride + 1;
    const uint8_t* c = cost_row + static_cast<std::size_t>(x) * disparities;
    int16_t min_a, min_b, min_c, min_h;
    int16_t* out = kCombine ? s.row_sum.data() + static_cast<std::size_t>(x) * disparities
                            : store + static_cast<std::size_t>(width - 1 - i) * disparities;
    // A stored row is laid out in the order the other sweep visits its pixels, so that the reader,
    // which has the more memory to wait for, walks forwards (a third faster on one core).
    const int16_t* in = kCombine ? other + static_cast<std::size_t>(i) * disparities : nullptr;
    const uint8_t centre = s.grey[x];
    const auto jump = [&](uint8_t other) { return s.jump_penalty[centre > other ? centre - other : other - centre]; };
    const int16_t p2a = jump(s.grey_previous[std::max(x - 1, 0)]), p2b = jump(s.grey_previous[x]);
    const int16_t p2c = jump(s.grey_previous[std::min(x + 1, width - 1)]), p2h = jump(s.grey[i > 0 ? x - dx : x]);
    PathStep<kCombine>(c, pa, pb, pc, h_prev, ma, mb, mc, h_min, p1, p2a, p2b, p2c, p2h, na, nb, nc, h_next, in, out,
                       disparities, min_a, min_b, min_c, min_h);
    s.current_min[0][xi] = min_a;
    s.current_min[1][xi] = min_b;
    s.current_min[2][xi] = min_c;
    std::swap(h_prev, h_next);
    h_min = min_h;
  }
}

// One row of a sweep, for each instruction set: stores its sums when `other` is null, else
// completes the row with them.
CONFMAP_INLINE void SweepRowBody(SweepState& s, const uint8_t* cost_row, int dx, int16_t p1, const int16_t* other,
                                 int16_t* store) {
  if (other == nullptr)
    SweepRowImpl<false>(s, cost_row, dx, p1, nullptr, store);
  else
    SweepRowImpl<true>(s, cost_row, dx, p1, other, nullptr);
}
CONFMAP_ROW_KERNEL void SweepRowPortable(SweepState& s, const uint8_t* cost_row, int dx, int16_t p1,
                                         const int16_t* other, int16_t* store) {
  SweepRowBody(s, cost_row, dx, p1, other, store);
}
#ifdef CONFMAP_HAS_AVX512_KERNELS
CONFMAP_AVX512_KERNEL void SweepRowAvx512(SweepState& s, const uint8_t* cost_row, int dx, int16_t p1,
                                          const int16_t* other, int16_t* store) {
  SweepRowBody(s, cost_row, dx, p1, other, store);
}
#endif
void SweepRow(SweepState& s, const uint8_t* cost_row, int dx, int16_t p1, const int16_t* other, int16_t* store) {
#ifdef CONFMAP_HAS_AVX512_KERNELS
  if (CpuHasAvx512Kernels()) return SweepRowAvx512(s, cost_row, dx, p1, other, store);
#endif
  SweepRowPortable(s, cost_row, dx, p1, other, store);
}

// Sub-pixel disparity in 1/16 px from the parabola through the costs at best − 1, best, best + 1
// (OpenCV's fixed-point formula).
CONFMAP_INLINE int16_t Parabola(int best, int before, int at, int after) {
  const int denom = std::max(before + after - 2 * at, 1);
  return static_cast<int16_t>(best * CensusSgm::kDispScale + ((before - after) * CensusSgm::kDispScale + denom) / (2 * denom));
}

// Left view: winner-take-all over cost[0, count) with OpenCV's uniqueness test (no disparity
// further than one pixel from the winner may cost less than best·100/(100 − uniqueness)) and the
// parabola fit; −1 when the winner is not unique. Each pass is one vectorisable loop.
CONFMAP_INLINE int16_t LeftWinner(const int16_t* __restrict cost, int count, int uniqueness) {
  int32_t key = INT32_MAX;  // cost · 1024 + d: the minimum is the first cheapest disparity
  for (int d = 0; d < count; ++d) key = std::min(key, (static_cast<int32_t>(cost[d]) << 10) | d);
  const int best = key & 1023, best_cost = key >> 10;
  // cost · (100 − u) < best · 100  ⟺  cost ≤ (best · 100 − 1) / (100 − u) for integers.
  const int limit = uniqueness >= 100 ? INT16_MAX : (best_cost * 100 - 1) / (100 - uniqueness);
  int rivals = 0;
  for (int d = 0; d < count; ++d) rivals += cost[d] <= limit;
  for (int d = std::max(best - 1, 0); d <= std::min(best + 1, count - 1); ++d) rivals -= cost[d] <= limit;
  if (rivals > 0) return -1;
  if (best == 0 || best == count - 1) return static_cast<int16_t>(best * CensusSgm::kDispScale);
  return Parabola(best, cost[best - 1], best_cost, cost[best + 1]);
}

// Right view: right pixel x − d sees left pixel x at disparity d, so one pass over the row's
// volume keeps each right pixel's cheapest disparity. Indexed by j = W − 1 − (x − d), which runs
// forwards with d and so vectorises. No uniqueness test: the right view only feeds the left-right
// consistency term, where a wrong right disparity lowers the confidence rather than adding a point.
CONFMAP_ROW_KERNEL void RightWinners(const int16_t* __restrict sums, int width, int disparities,
                                     int16_t* __restrict best_cost, int16_t* __restrict best_d, int16_t* out) {
  std::fill(best_cost, best_cost + width, kSentinel);
  std::fill(best_d, best_d + width, int16_t{0});
  for (int x = 0; x < width; ++x) {
    const int16_t* __restrict at = sums + static_cast<std::size_t>(x) * disparities;
    const int count = std::min(disparities, x + 1);
    int16_t* __restrict bc = best_cost + (width - 1 - x);
    int16_t* __restrict bd = best_d + (width - 1 - x);
    CONFMAP_IVDEP
    for (int d = 0; d < count; ++d) {
      const bool better = at[d] < bc[d];
      bc[d] = better ? at[d] : bc[d];
      bd[d] = better ? static_cast<int16_t>(d) : bd[d];
    }
  }
  for (int xr = 0; xr < width; ++xr) {
    const int j = width - 1 - xr, d = best_d[j], count = std::min(disparities, width - xr);
    const auto cost = [&](int k) { return sums[static_cast<std::size_t>(xr + k) * disparities + k]; };
    out[xr] = d == 0 || d >= count - 1 ? static_cast<int16_t>(d * CensusSgm::kDispScale)
                                        : Parabola(d, cost(d - 1), best_cost[j], cost(d + 1));
  }
}

// Every disparity is searched, also those whose match leaves the right image: near the left edge
// the paths carry the true disparity in from the right, as OpenCV's matcher does on the padded
// pair.
CONFMAP_INLINE void LeftWinnersBody(const int16_t* sums, int width, int disparities, int uniqueness, int16_t* out) {
  for (int x = 0; x < width; ++x)
    out[x] = LeftWinner(sums + static_cast<std::size_t>(x) * disparities, disparities, uniqueness);
}
CONFMAP_ROW_KERNEL void LeftWinnersPortable(const int16_t* sums, int width, int disparities, int uniqueness,
                                            int16_t* out) {
  LeftWinnersBody(sums, width, disparities, uniqueness, out);
}
#ifdef CONFMAP_HAS_AVX512_KERNELS
CONFMAP_AVX512_KERNEL void LeftWinnersAvx512(const int16_t* sums, int width, int disparities, int uniqueness,
                                             int16_t* out) {
  LeftWinnersBody(sums, width, disparities, uniqueness, out);
}
#endif
void LeftWinners(const int16_t* sums, int width, int disparities, int uniqueness, int16_t* out) {
#ifdef CONFMAP_HAS_AVX512_KERNELS
  if (CpuHasAvx512Kernels()) return LeftWinnersAvx512(sums, width, disparities, uniqueness, out);
#endif
  LeftWinnersPortable(sums, width, disparities, uniqueness, out);
}

}  // namespace

CensusSgm::~CensusSgm() = default;

CensusSgm::CensusSgm(const CensusSgmParams& params) : params_(params) {
  const int n = params.num_disparities;
  if (n < 16 || n % 16 != 0 || n > 1024)
    Fail("sgbm.num_disparities: expected a multiple of 16 in [16, 1024], got {}", n);
  // Eight paths of at most 124 + p2 each (census bits, gradient, jump) must add up within int16.
  if (params.p1 < 1 || params.p2 <= params.p1 || params.p2 > 1000)
    Fail("sgbm.p2: census mode expects 1 ≤ p1 < p2 ≤ 1000, got p1 = {}, p2 = {}", params.p1, params.p2);
  if (params.uniqueness < 0 || params.uniqueness > 100)
    Fail("sgbm.uniqueness: expected 0..100 percent, got {}", params.uniqueness);
  for (int diff = 0; diff < 256; ++diff)
    jump_penalty_[diff] = static_cast<int16_t>(
        std::max(params.p1 + 1, params.p2 * kAdaptiveP2Levels / (kAdaptiveP2Levels + diff)));
}

namespace census_internal {
namespace {

// What both sweeps read and where they write: the census words, gradients and the stored
// half-sums of a frame, and the disparity images.
struct SweepFrame {
  const cv::Mat& left;
  const uint64_t* census_left;
  const uint64_t* census_right;  // each row reversed
  cv::Mat left_gradient, right_gradient_reversed;
  int16_t* partial;
  int split;  // rows [0, split) are completed by the bottom-up sweep, the rest by the top-down one
  int uniqueness;
  int16_t p1;
  cv::Mat& left_disparity;
  cv::Mat* right_disparity;
};

// One sweep over every row, top-down or bottom-up. It stores the rows the other sweep completes,
// and completes the others once the other sweep has stored them (`other_done` rows so far).
void Sweep(SweepState& s, bool down, const SweepFrame& f, std::atomic<int>& done, const std::atomic<int>& other_done) {
  const int height = f.left.rows, width = f.left.cols, disparities = s.disparities;
  const std::size_t row_volume = static_cast<std::size_t>(width) * disparities;
  for (int i = 0; i < height; ++i) {
    const int y = down ? i : height - 1 - i;
    s.grey = f.left.ptr<uint8_t>(y);
    s.grey_previous = f.left.ptr<uint8_t>(i > 0 ? y - (down ? 1 : -1) : y);
    // Each sweep computes a row's costs where it needs them: twice the popcounts of one shared
    // volume, but no H × W × D volume to write and read back twice.
    const std::size_t offset = static_cast<std::size_t>(y) * width;
    CostRow(f.census_left + offset, f.census_right + offset, f.left_gradient.ptr<uint8_t>(y),
            f.right_gradient_reversed.ptr<uint8_t>(y), width, disparities, s.cost_row.data());
    int16_t* partial_row = f.partial + row_volume * y;
    const bool complete = down ? y >= f.split : y < f.split;
    if (!complete) {
      SweepRow(s, s.cost_row.data(), down ? 1 : -1, f.p1, nullptr, partial_row);
    } else {
      const int needed = down ? height - y : y + 1;
      while (other_done.load(std::memory_order_acquire) < needed) std::this_thread::yield();
      SweepRow(s, s.cost_row.data(), down ? 1 : -1, f.p1, partial_row, nullptr);
      LeftWinners(s.row_sum.data(), width, disparities, f.uniqueness, f.left_disparity.ptr<int16_t>(y));
      if (f.right_disparity != nullptr)
        RightWinners(s.row_sum.data(), width, disparities, s.right_cost.data(), s.right_d.data(),
                     f.right_disparity->ptr<int16_t>(y));
    }
    s.NextRow();
    done.store(i + 1, std::memory_order_release);
  }
}

}  // namespace
}  // namespace census_internal

void CensusSgm::Match(const cv::Mat& left, const cv::Mat& right, int threads, cv::Mat& left_disparity,
                      cv::Mat* right_disparity) const {
  using census_internal::SweepState;
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1 || left.size() != right.size())
    Fail("census matcher: expected two 8-bit grey images of one size");
  std::lock_guard<std::mutex> lock(mutex_);
  const int height = left.rows, width = left.cols, disparities = params_.num_disparities;
  threads = ResolveThreadCount(threads);

  CensusTransform(left, threads, census_left_);
  CensusTransform(right, threads, census_right_);
  ParallelFor(height, threads, [&](std::size_t y) {
    std::reverse(census_right_.begin() + y * width, census_right_.begin() + (y + 1) * width);
  });
  partial_.resize(static_cast<std::size_t>(width) * disparities * height);
  left_disparity.create(left.size(), CV_16S);
  if (right_disparity != nullptr) right_disparity->create(left.size(), CV_16S);
  // The top-down sweep stores rows [0, split) for the bottom-up one to complete, and completes
  // rows [split, height) from what that one stored; each row is completed once, by the sweep that
  // reaches it second. On two threads the sweeps meet in the middle and neither waits long.
  census_internal::SweepFrame frame{left, census_left_.data(), census_right_.data(), ClippedGradient(left), cv::Mat(),
                                    partial_.data(), threads >= 2 ? height / 2 : height, params_.uniqueness,
                                    static_cast<int16_t>(params_.p1), left_disparity, right_disparity};
  cv::flip(ClippedGradient(right), frame.right_gradient_reversed, 1);
  for (auto& state : sweep_states_) {
    if (!state || state->width != width || state->disparities != disparities)
      state = std::make_unique<SweepState>(width, disparities);
    else
      state->Reset();
    state->jump_penalty = jump_penalty_;
  }
  std::atomic<int> rows_down{0}, rows_up{0};
  auto sweep = [&](bool down) {
    census_internal::Sweep(*sweep_states_[down ? 0 : 1], down, frame, down ? rows_down : rows_up,
                           down ? rows_up : rows_down);
  };
  if (frame.split < height) {
    std::thread up([&] { sweep(false); });
    sweep(true);
    up.join();
  } else {
    sweep(true);
    sweep(false);
  }
}

}  // namespace confmap
