// confmap's own semi-global matcher, the classical matcher's `census` mode. Owns: the 9×7 census
// transform and gradient term of the matching cost (each sweep computes a row's costs as it reaches
// it: no cost volume is stored), aggregation along eight symmetric paths with an
// intensity-adaptive jump penalty, and the winner-take-all with uniqueness check and parabola fit
// for both views, taken from the one aggregated volume (the right view's disparity costs nothing but
// its winner search). Does not own: the median and speckle
// filtering, features or the confidence (sgbm_matcher.cc and confidence.h).
//
// Why eight symmetric paths: OpenCV's single-pass modes aggregate vertical paths from above only and
// lag on floors (sgbm.bidirectional); the sweep here runs top-down and bottom-up at once, one thread
// each, so it has no lag to cancel and no second run to pay for.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

namespace confmap {

namespace census_internal {
struct SweepState;  // one sweep's path buffers (census_sgm.cc)
}  // namespace census_internal

struct CensusSgmParams {
  int num_disparities = 128;  // the search range is [0, num_disparities), a multiple of 16
  int p1 = 20;                // penalty for a one-pixel disparity step along a path, in cost units
  int p2 = 240;               // penalty for larger steps where the grey level does not change
  int uniqueness = 7;         // percent: the best cost must beat every other by this margin
};

class CensusSgm {
 public:
  static constexpr int kCensusWidth = 9, kCensusHeight = 7;  // 62 comparisons: one 64-bit word
  static constexpr int kDispScale = 16;                      // outputs are fixed point, as OpenCV's

  // Throws confmap::Error naming the sgbm.* field that is out of range.
  explicit CensusSgm(const CensusSgmParams& params);
  ~CensusSgm();

  // left, right: 8-bit grey, same size. Fills left_disparity (and right_disparity unless null) with
  // CV_16S disparities in 1/16 px, −1 where there is none. Uses two threads when `threads` ≥ 2.
  // The buffers (the stored half-sums, the path rows) are kept from one call to the next; calls on
  // one object are serialised.
  void Match(const cv::Mat& left, const cv::Mat& right, int threads, cv::Mat& left_disparity,
             cv::Mat* right_disparity) const;

 private:
  CensusSgmParams params_;
  int16_t jump_penalty_[256];  // P2 by |ΔI| between neighbouring grey levels (adaptive P2)
  mutable std::mutex mutex_;
  mutable std::vector<int16_t> partial_;   // H × W × D: one sweep's four paths, for the other to add
  mutable std::vector<uint64_t> census_left_, census_right_;
  mutable std::unique_ptr<census_internal::SweepState> sweep_states_[2];  // top-down, bottom-up
};

}  // namespace confmap
