#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/stereo/stereo.h"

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

}  // namespace
}  // namespace confmap
