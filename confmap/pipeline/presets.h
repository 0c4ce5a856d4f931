// Named bundles of option values: `realtime` (the default), `quality` and `paper`. Owns: which
// fields each preset sets and their values, and the preset's name in YAML and on the command line.
// and LoadWithPreset, the one rule every shell (the command line, the ROS node, Python) loads its
// options by: the preset first, then the config's keys, then the shell's own overrides.
//
//   realtime  census SGM (both views from one pass) and the left-right times agreement confidence:
//             the cues that pay for their time on two cores (docs/benchmarks.md, "Presets")
//   quality   OpenCV's 3-way SGBM, both views, both scan directions, the combined confidence
//             (cosine^0.1 · left-right · agreement)
//   paper     the seed's method: RAFT-Stereo (raft.weights required), the cosine confidence, the
//             C₁/C₂ confidence weights and the averaged weight update
#pragma once

#include <optional>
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

// The one rule of every shell: the preset (`forced`, the command line's or the node's parameter,
// else the config's top-level `preset:`, else realtime) applied to `target`, the part of `options`
// a preset sets; then the config's keys (`root`, a YAML map read from `where`; null = none) over
// it. The shell applies its own overrides (flags, parameters) after. Returns the preset applied.
template <typename Options, typename Target>
Preset LoadWithPreset(YAML::Node root, const std::string& where, std::optional<Preset> forced, Options& options,
                      Target& target) {
  Preset preset = forced.value_or(kDefaultPreset);
  // The preset is taken out of the config before its keys are read, and applied before them, so
  // the config's own values win over the preset's.
  if (root.IsMap())
    TakePreset(root, where, [&](const std::string& name, const std::string& at) {
      const Preset from_file = EnumFromString<Preset>(name, at);
      if (!forced) preset = from_file;
    });
  ApplyPreset(preset, target);
  ReadOptionsYaml(root, where, options);
  return preset;
}

// The line that heads an echoed config.yaml: "preset: realtime\n".
std::string PresetYamlLine(Preset preset);

}  // namespace confmap
