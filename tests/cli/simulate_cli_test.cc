// `confmap simulate` into a folder that already holds a data set.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/cli.h"

namespace confmap {
namespace {

using testing::RunCommand;
namespace fs = std::filesystem;

std::size_t Files(const std::string& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

// A second simulate replaces the first one's data set whole: its frames, sizes and format, so the
// folder never mixes a sensor.yaml of one run with the images of another.
TEST(SimulateCli, ASecondRunReplacesTheFirstsDataSet) {
  const std::string d = testing::FreshTempDir("simulate_twice");
  auto first = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 6 --width 200 --height 150 --out " + d);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_EQ(Files(d + "/mav0/cam0/data"), 6u);
  auto tum = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 4 --width 160 --height 120 --format tum --out " + d);
  ASSERT_EQ(tum.exit_code, 0) << tum.output;
  EXPECT_FALSE(fs::exists(d + "/mav0")) << "the EuRoC run's frames stayed beside the TUM run's";
  EXPECT_EQ(Files(d + "/rgb"), 4u);
  auto again = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 3 --width 160 --height 120 --out " + d);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(Files(d + "/mav0/cam0/data"), 3u);
  EXPECT_FALSE(fs::exists(d + "/rgb"));
  EXPECT_NE(testing::ReadFile(d + "/mav0/cam0/sensor.yaml").find("resolution: [160, 120]"), std::string::npos);
}

// A folder holding a recording that simulate did not write is refused in one line, untouched.
// Control: the same folder marked as a simulation's is cleared.
TEST(SimulateCli, RefusesAFolderHoldingSomeoneElsesDataSet) {
  const std::string d = testing::FreshTempDir("simulate_foreign");
  fs::create_directories(d + "/mav0/cam0/data");
  std::ofstream(d + "/mav0/cam0/data/1403636579763555584.png") << "a real frame";
  auto r = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 2 --width 160 --height 120 --out " + d);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(d + ": holds a data set that confmap simulate did not write (mav0); choose another --out"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(d + "/mav0/cam0/data/1403636579763555584.png"));
  std::ofstream(d + "/simulation.yaml") << "scene: tank\n";
  r = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 2 --width 160 --height 120 --out " + d);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(d + "/mav0/cam0/data/1403636579763555584.png"));
  EXPECT_EQ(Files(d + "/mav0/cam0/data"), 2u);
}

}  // namespace
}  // namespace confmap
