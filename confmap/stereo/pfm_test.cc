#include "confmap/stereo/pfm.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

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

}  // namespace
}  // namespace confmap
