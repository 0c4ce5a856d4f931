// The real recordings under CONFMAP_REAL_DATA_DIR (EuRoC frames, stereo pairs with ground truth,
// Kalibr files). Tests that need them skip, naming the missing path, when the folder is absent.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace confmap::testing {

// The path of `relative` under the real-data folder.
inline std::string RealDataPath(const std::string& relative) {
  return std::string(CONFMAP_REAL_DATA_DIR) + "/" + relative;
}

}  // namespace confmap::testing

// Skips the current test unless `relative` exists under the real-data folder.
#define CONFMAP_REQUIRE_REAL_DATA(relative)                                                     \
  do {                                                                                          \
    if (!std::filesystem::exists(::confmap::testing::RealDataPath(relative)))                   \
      GTEST_SKIP() << "real data not present: " << ::confmap::testing::RealDataPath(relative); \
  } while (0)
