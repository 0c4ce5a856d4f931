// The real recordings under CONFMAP_REAL_DATA_DIR (EuRoC frames, stereo pairs with ground truth,
// Kalibr files): the environment variable of that name when set, else the folder CMake was given
// (../shared/real beside the source tree). Tests that need them skip, naming the missing path, when
// the folder is absent, and have "Real" in their names, so that CTest labels them `real`.
#pragma once

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace confmap::testing {

// The path of `relative` under the real-data folder.
inline std::string RealDataPath(const std::string& relative) {
  const char* dir = std::getenv("CONFMAP_REAL_DATA_DIR");
  return std::string(dir && *dir ? dir : CONFMAP_REAL_DATA_DIR) + "/" + relative;
}

// Fails the current test unless its name says "Real" (the label rule above).
inline void ExpectNamedReal() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = std::string(info->test_suite_name()) + "." + info->name();
  EXPECT_NE(name.find("Real"), std::string::npos) << name << " reads real data: put Real in its name";
}

// The image names a EuRoC camera folder's data.csv lists, in its order (cam_dir: ".../mav0/cam0/").
inline std::vector<std::string> EurocImageNames(const std::string& cam_dir) {
  std::ifstream index(cam_dir + "data.csv");
  std::vector<std::string> names;
  for (std::string line; std::getline(index, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::string name = line.substr(line.find(',') + 1);
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    names.push_back(name);
  }
  return names;
}

}  // namespace confmap::testing

// Skips the current test unless `relative` exists under the real-data folder.
#define CONFMAP_REQUIRE_REAL_DATA(relative)                                                     \
  do {                                                                                          \
    ::confmap::testing::ExpectNamedReal();                                                      \
    if (!std::filesystem::exists(::confmap::testing::RealDataPath(relative)))                   \
      GTEST_SKIP() << "real data not present: " << ::confmap::testing::RealDataPath(relative); \
  } while (0)
