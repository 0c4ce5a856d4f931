// How a depth source's confidence image reads, for the sources that publish one (a ZED, a
// network) and for the simulator that imitates them:
//   unit  [0, 1], higher = more confident (confmap's own, most networks')
//   zed   0–100, lower = more confident (the ZED SDK's confidence map): c = 1 − v/100
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"

namespace confmap {

enum class ConfidenceConvention { kUnit, kZed };

template <>
struct EnumNames<ConfidenceConvention> {
  static const std::vector<std::pair<ConfidenceConvention, std::string>>& Get() {
    static const std::vector<std::pair<ConfidenceConvention, std::string>> names{{ConfidenceConvention::kUnit, "unit"},
                                                                                {ConfidenceConvention::kZed, "zed"}};
    return names;
  }
};

}  // namespace confmap
