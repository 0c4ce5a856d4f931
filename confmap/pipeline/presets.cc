#include "confmap/pipeline/presets.h"

#include "confmap/core/error.h"

namespace confmap {

const std::vector<std::pair<Preset, std::string>>& EnumNames<Preset>::Get() {
  static const std::vector<std::pair<Preset, std::string>> names{
      {Preset::kRealtime, "realtime"}, {Preset::kQuality, "quality"}, {Preset::kPaper, "paper"}};
  return names;
}

namespace {

// The stereo fields every preset sets, so applying one after another leaves no trace of the first.
struct StereoPresetValues {
  MatcherKind matcher;
  SgbmMode sgbm_mode;
  ConfidenceMode confidence;
  float cosine_exponent;  // realtime's 0: left-right · agreement, no feature maps
};

StereoPresetValues ValuesOf(Preset preset) {
  switch (preset) {
    case Preset::kRealtime:
      return {MatcherKind::kSgbm, SgbmMode::kCensus, ConfidenceMode::kCombined, 0.0f};
    case Preset::kQuality:
      return {MatcherKind::kSgbm, SgbmMode::kThreeWay, ConfidenceMode::kCombined, 0.1f};
    case Preset::kPaper:
      break;
  }
  return {MatcherKind::kRaft, SgbmMode::kThreeWay, ConfidenceMode::kCosine, 0.1f};
}

}  // namespace

void ApplyPreset(Preset preset, StereoOptions& o) {
  const StereoPresetValues v = ValuesOf(preset);
  o.matcher = v.matcher;
  o.sgbm.mode = v.sgbm_mode;
  o.sgbm.bidirectional = true;  // for every preset (census has no vertical lag to cancel and ignores it)
  o.confidence.mode = v.confidence;
  o.confidence.cosine_exponent = v.cosine_exponent;
}

void ApplyPreset(Preset preset, MapperOptions& o) {
  ApplyPreset(preset, o.stereo);
  const bool paper = preset == Preset::kPaper;
  o.tsdf.weighting = paper ? Weighting::kConfidence : Weighting::kConfidenceInverseSquare;
  o.tsdf.weight_update = paper ? WeightUpdate::kAverage : WeightUpdate::kDecoupled;
}

void CheckPresetInputs(Preset preset, const StereoOptions& o, const std::string& context) {
  if (preset == Preset::kPaper && o.matcher == MatcherKind::kRaft && o.raft.weights.empty())
    Fail("{}: preset paper runs RAFT-Stereo: give its checkpoint with --weights FILE", context);
}

std::string PresetYamlLine(Preset preset) { return "preset: " + EnumToString(preset) + "\n"; }

}  // namespace confmap
