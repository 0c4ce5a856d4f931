#include "confmap/stereo/pfm.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

TEST(Pfm, RoundTripKeepsValuesAndNaN) {
  cv::Mat image(3, 4, CV_32F);
  for (int i = 0; i < 12; ++i) image.at<float>(i / 4, i % 4) = 0.5f * i;
  image.at<float>(1, 2) = std::nanf("");
  const std::string path =
      (std::filesystem::temp_directory_path() / ("confmap_pfm_" + std::to_string(::getpid()) + ".pfm")).string();
  WritePfm(path, image);
  const cv::Mat back = ReadPfm(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(back.at<float>(0, 1), 0.5f);  // top row stays on top
  EXPECT_EQ(back.at<float>(2, 3), 5.5f);
  EXPECT_TRUE(std::isnan(back.at<float>(1, 2)));
}

TEST(Pfm, RejectsOtherFiles) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("confmap_notpfm_" + std::to_string(::getpid()) + ".pfm")).string();
  std::ofstream(path) << "P5\n2 2\n255\n....";
  EXPECT_THROW(ReadPfm(path), Error);
  std::filesystem::remove(path);
  EXPECT_THROW(ReadPfm(path), Error);
}

std::string TempPfm(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("confmap_" + name + "_" + std::to_string(::getpid()) + ".pfm"))
      .string();
}

// Writes `header` then the floats 1..6 (a 3x2 image, file rows bottom-to-top), big-endian or not.
void WriteSixFloats(const std::string& path, const std::string& header, bool big_endian) {
  std::ofstream out(path, std::ios::binary);
  out << header;
  for (int i = 1; i <= 6; ++i) {
    float f = static_cast<float>(i);
    uint32_t word;
    std::memcpy(&word, &f, 4);
    if (big_endian) word = __builtin_bswap32(word);
    out.write(reinterpret_cast<const char*>(&word), 4);
  }
}

TEST(Pfm, HeaderLinesWithTrailingSpacesKeepTheDataAligned) {
  // Trailing spaces and "\r\n" as other tools write them; the floats follow the third '\n'.
  const std::string path = TempPfm("pfm_spaces");
  for (const std::string header : {"Pf \n3 2  \n-1.000000   \n", "Pf\r\n3 2\r\n-0.003922\r\n", "Pf\n 3  2 \n -1 \n"}) {
    WriteSixFloats(path, header, false);
    const cv::Mat image = ReadPfm(path);
    ASSERT_EQ(image.size(), cv::Size(3, 2)) << header;
    // First row in the file is the bottom row.
    EXPECT_EQ(image.at<float>(1, 0), 1.0f) << header;
    EXPECT_EQ(image.at<float>(1, 2), 3.0f) << header;
    EXPECT_EQ(image.at<float>(0, 0), 4.0f) << header;
    EXPECT_EQ(image.at<float>(0, 2), 6.0f) << header;
  }
  WriteSixFloats(path, "Pf\n3 2 \n1.0 \n", true);  // positive scale: big-endian
  const cv::Mat big = ReadPfm(path);
  EXPECT_EQ(big.at<float>(1, 1), 2.0f);
  EXPECT_EQ(big.at<float>(0, 2), 6.0f);
  WriteSixFloats(path, "Pf\n3 2 x\n-1\n", false);
  EXPECT_THROW(ReadPfm(path), Error);
  WriteSixFloats(path, "Pf\n3 2\n", false);
  EXPECT_THROW(ReadPfm(path), Error);  // the floats' bytes are no scale line
  std::filesystem::remove(path);
}

// Values below were decoded from the files' bytes outside confmap (header length, then
// little-endian float32 rows bottom-to-top).
TEST(Pfm, AHeaderAskingForMoreThanTheFileHoldsIsRefusedBeforeAllocating) {
  const std::string path = TempPfm("huge");
  WriteSixFloats(path, "Pf\n100000 100000\n-1\n", false);  // 40 GB claimed, 24 bytes present
  try {
    ReadPfm(path);
    ADD_FAILURE() << "a 100000x100000 header was believed";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": the header says 100000x100000 floats (40000000000 bytes), the file has 24 after its header");
  }
  WriteSixFloats(path, "Pf\n3 2\n-1\n", false);  // control: the same data with a true header reads
  EXPECT_EQ(ReadPfm(path).total(), 6u);
  std::filesystem::remove(path);
}

TEST(Pfm, ReadsRealMiddlebury2014GroundTruthWithNegativeScale) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2014q_motorcycle/disp0GT.pfm");
  // Header "Pf\n741 497\n-0.003922\n": the scale 1/255 only says little-endian.
  const cv::Mat d = ReadPfm(testing::RealDataPath("stereo/mb2014q_motorcycle/disp0GT.pfm"));
  ASSERT_EQ(d.size(), cv::Size(741, 497));
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 11.36392593383789f);
  EXPECT_FLOAT_EQ(d.at<float>(496, 0), 59.50613784790039f);
  EXPECT_FLOAT_EQ(d.at<float>(50, 100), 11.587234497070312f);
  int finite = 0;
  double lo = 1e9, hi = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      const float v = d.at<float>(y, x);
      if (!std::isfinite(v)) continue;
      ++finite;
      lo = std::min<double>(lo, v);
      hi = std::max<double>(hi, v);
    }
  EXPECT_EQ(finite, 360593);  // the rest is inf (unknown)
  EXPECT_NEAR(lo, 9.17755, 1e-4);
  EXPECT_NEAR(hi, 62.87735, 1e-4);  // within calib.txt's vmin 7 .. vmax 65
}

TEST(Pfm, ReadsRealEth3dGroundTruth) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/eth3d_playground/disp0.pfm");
  const cv::Mat d = ReadPfm(testing::RealDataPath("stereo/eth3d_playground/disp0.pfm"));
  ASSERT_EQ(d.size(), cv::Size(941, 490));
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 4.662651538848877f);
  EXPECT_FLOAT_EQ(d.at<float>(400, 800), 4.6512556076049805f);
  EXPECT_EQ(d.at<float>(489, 0), std::numeric_limits<float>::infinity());
  EXPECT_EQ(cv::countNonZero((d == d) & (d < std::numeric_limits<float>::infinity())), 228855);
}

}  // namespace
}  // namespace confmap
