// Named bundles of option values: `realtime` (the default), `quality` and `paper`. Owns: which
// fields each preset sets and their values, and the preset's name in YAML and on the command line.
// Does not own: when a preset is applied; every loader applies it before the config file and the
// command line, so both override it (core/options.h, apps/command.h, the ROS node, Python).
//
//   realtime  census SGM (both views from one pass) and the left-right times agreement confidence:
//             the cues that pay for their time on two cores (docs/benchmarks.md, "Presets")
//   quality   OpenCV's 3-way SGBM, both views, both scan directions, the combined confidence
//             (cosine^0.1 · left-right · agreement)
//   paper     the seed's method: RAFT-Stereo (raft.weights required), the cosine confidence, the
//             C₁/C₂ confidence weights and the averaged weight update
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/pipeline/mapper.h"

namespace confmap {

enum class Preset { kRealtime, kQuality, kPaper };

template <>
struct EnumNames<Preset> {
  static const std::vector<std::pair<Preset, std::string>>& Get();
};

// The preset whose values the plain structs' defaults are.
inline constexpr Preset kDefaultPreset = Preset::kRealtime;

// Sets the matcher, SGBM mode and scan directions, and the confidence; leaves every other field.
void ApplyPreset(Preset preset, StereoOptions& options);
// The stereo fields above, and the TSDF's weighting and weight update.
void ApplyPreset(Preset preset, MapperOptions& options);

// Throws naming `context` (the weights field) when the options cannot run the preset: paper
// without raft.weights.
void CheckPresetInputs(Preset preset, const StereoOptions& options, const std::string& context);

// The line that heads an echoed config.yaml: "preset: realtime\n".
std::string PresetYamlLine(Preset preset);

}  // namespace confmap
