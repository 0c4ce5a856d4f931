#include "confmap/pipeline/presets.h"

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

std::string Yaml(MapperOptions o) { return OptionsToYaml(o); }

MapperOptions With(Preset preset) {
  MapperOptions o;
  ApplyPreset(preset, o);
  return o;
}

TEST(Presets, ThePlainDefaultsAreTheRealtimePreset) {
  EXPECT_EQ(Yaml(MapperOptions()), Yaml(With(Preset::kRealtime)));
  // Control: the other presets do change the defaults.
  EXPECT_NE(Yaml(MapperOptions()), Yaml(With(Preset::kQuality)));
  EXPECT_NE(Yaml(MapperOptions()), Yaml(With(Preset::kPaper)));
}

TEST(Presets, EachSetsTheSameFieldsSoTheLastOneAppliedWins) {
  for (Preset first : {Preset::kRealtime, Preset::kQuality, Preset::kPaper})
    for (Preset second : {Preset::kRealtime, Preset::kQuality, Preset::kPaper}) {
      MapperOptions o;
      ApplyPreset(first, o);
      ApplyPreset(second, o);
      EXPECT_EQ(Yaml(o), Yaml(With(second))) << EnumToString(first) << " then " << EnumToString(second);
      // The control: the presets differ, so the second one had something to undo (an ApplyPreset
      // that changed nothing would pass the line above).
      if (first != second) {
        EXPECT_NE(Yaml(With(first)), Yaml(With(second))) << EnumToString(first);
      }
    }
}

TEST(Presets, LeaveTheFieldsTheyDoNotNameAlone) {
  MapperOptions o;
  o.tsdf.voxel_size = 0.07f;
  o.stereo.depth.min_confidence = 0.3f;
  o.stereo.sgbm.num_disparities = 64;
  ApplyPreset(Preset::kQuality, o);
  EXPECT_FLOAT_EQ(o.tsdf.voxel_size, 0.07f);
  EXPECT_FLOAT_EQ(o.stereo.depth.min_confidence, 0.3f);
  EXPECT_EQ(o.stereo.sgbm.num_disparities, 64);
}

TEST(Presets, SetTheValuesTheirDocumentationStates) {
  const MapperOptions realtime = With(Preset::kRealtime);
  EXPECT_EQ(realtime.stereo.matcher, MatcherKind::kSgbm);
  EXPECT_EQ(realtime.stereo.sgbm.mode, SgbmMode::kCensus);
  EXPECT_FALSE(NeedsFeatures(realtime.stereo.confidence));  // no feature maps on two cores

  const MapperOptions quality = With(Preset::kQuality);
  EXPECT_EQ(quality.stereo.sgbm.mode, SgbmMode::kThreeWay);
  EXPECT_TRUE(quality.stereo.sgbm.bidirectional);
  EXPECT_EQ(quality.stereo.confidence.mode, ConfidenceMode::kCombined);
  EXPECT_TRUE(NeedsFeatures(quality.stereo.confidence));

  const MapperOptions paper = With(Preset::kPaper);
  EXPECT_EQ(paper.stereo.matcher, MatcherKind::kRaft);
  EXPECT_EQ(paper.stereo.confidence.mode, ConfidenceMode::kCosine);
  EXPECT_EQ(paper.tsdf.weighting, Weighting::kConfidence);
  EXPECT_EQ(paper.tsdf.weight_update, WeightUpdate::kAverage);
  EXPECT_EQ(realtime.tsdf.weight_update, WeightUpdate::kDecoupled);
}

TEST(Presets, PaperWithoutACheckpointIsRefusedByName) {
  StereoOptions o;
  ApplyPreset(Preset::kPaper, o);
  try {
    CheckPresetInputs(Preset::kPaper, o, "raft.weights");
    ADD_FAILURE() << "the paper preset ran without weights";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("raft.weights"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--weights"), std::string::npos) << e.what();
  }
  o.raft.weights = "raftstereo-eth3d.pth";
  EXPECT_NO_THROW(CheckPresetInputs(Preset::kPaper, o, "raft.weights"));
  // The paper preset with the classical matcher chosen over it needs no checkpoint.
  StereoOptions classical;
  ApplyPreset(Preset::kPaper, classical);
  classical.matcher = MatcherKind::kSgbm;
  EXPECT_NO_THROW(CheckPresetInputs(Preset::kPaper, classical, "raft.weights"));
}

}  // namespace
}  // namespace confmap
