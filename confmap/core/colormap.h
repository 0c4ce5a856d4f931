// Colour scales for pictures and coloured point clouds. The confidence scale is VIBGYOR (violet =
// lowest, red = highest) over a range fixed by options, never stretched per map, so two maps can
// be compared by colour.
#pragma once

#include <algorithm>
#include <cmath>

#include "confmap/core/mesh.h"

namespace confmap {

// Violet, indigo, blue, green, yellow, orange, red, linearly interpolated over [lo, hi]; values
// outside clamp to the ends, NaN gives grey; a range that is not one (NaN ends) gives violet.
inline Rgb Vibgyor(float value, float lo, float hi) {
  static constexpr float kStops[7][3] = {{148, 0, 211}, {75, 0, 130}, {0, 0, 255}, {0, 255, 0},
                                         {255, 255, 0}, {255, 127, 0}, {255, 0, 0}};
  if (std::isnan(value)) return {128, 128, 128};
  const float s = (value - lo) / std::max(hi - lo, 1e-12f);
  const float t = (s >= 0.0f ? std::min(s, 1.0f) : 0.0f) * 6.0f;  // NaN (from the range) → 0
  const int i = std::min(static_cast<int>(t), 5);
  const float f = t - i;
  Rgb out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(kStops[i][k] + f * (kStops[i + 1][k] - kStops[i][k]) + 0.5f);
  return out;
}

}  // namespace confmap
