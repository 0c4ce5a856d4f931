#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/stereo/stereo.h"
#include "confmap/stereo/stereo_rig.h"

namespace confmap {
namespace {

TEST(StereoOptions, YamlRoundTripAndUnknownKeysNamed) {
  StereoOptions options;
  options.sgbm.num_disparities = 224;
  options.features.kind = FeatureKind::kZeroMeanPatch;
  options.confidence.mode = ConfidenceMode::kCosine;
  options.depth.min_confidence = 0.4f;
  const std::string yaml = OptionsToYaml(options);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("confmap_stereo_opts_" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(path) << yaml;
  StereoOptions back;
  LoadOptionsFile(path, back);
  EXPECT_EQ(back.sgbm.num_disparities, 224);
  EXPECT_EQ(back.features.kind, FeatureKind::kZeroMeanPatch);
  EXPECT_EQ(back.confidence.mode, ConfidenceMode::kCosine);
  EXPECT_FLOAT_EQ(back.depth.min_confidence, 0.4f);

  std::ofstream(path) << "confidence:\n  mode: cosine\n  scale: 2\n";
  try {
    LoadOptionsFile(path, back);
    ADD_FAILURE() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("confidence"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("scale"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "features:\n  kind: sift\n";
  EXPECT_THROW(LoadOptionsFile(path, back), Error);
  std::filesystem::remove(path);
}

// Negative thread counts are refused by the stage's own key (they were taken for "all cores" by
// some loops and refused by others); the rig's alpha is checked for a rig that needs no
// rectification too. Controls: 0 threads and alpha 1 are accepted.
TEST(StereoOptions, NegativeThreadsAndAnAlphaOutsideTheUnitRangeAreRefusedByName) {
  StereoOptions options;
  options.threads = -1;
  try {
    StereoDepth depth(options);
    ADD_FAILURE() << "threads -1 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("stereo.threads:", 0), 0u) << e.what();
  }
  options.threads = 0;
  EXPECT_NO_THROW(StereoDepth{options});
  StereoCalibration c;
  c.cam0.K = c.cam1.K = cv::Matx33d(400, 0, 319.5, 0, 400, 239.5, 0, 0, 1);
  c.cam0.size = c.cam1.size = cv::Size(640, 480);
  c.T = cv::Vec3d(-0.1, 0, 0);
  for (double alpha : {std::nan(""), 2.0, -0.5}) {
    RectifyOptions r;
    r.alpha = alpha;
    EXPECT_THROW(StereoRig::From(c, cv::Size(), r), Error) << alpha;
  }
  RectifyOptions keep_all;
  keep_all.alpha = 1.0;
  EXPECT_FALSE(StereoRig::From(c, cv::Size(), keep_all).rectifies());
}

}  // namespace
}  // namespace confmap
