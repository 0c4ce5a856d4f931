// The torch-free part of the RAFT-Stereo backend: option names and the release presets.
#include <spdlog/fmt/fmt.h>

#include "confmap/stereo/raft/raft_matcher.h"

namespace confmap {

const std::vector<std::pair<RaftPreset, std::string>>& EnumNames<RaftPreset>::Get() {
  static const std::vector<std::pair<RaftPreset, std::string>> names = {
      {RaftPreset::kAuto, "auto"}, {RaftPreset::kDefault, "default"}, {RaftPreset::kRealtime, "realtime"}};
  return names;
}

const std::vector<std::pair<RaftNorm, std::string>>& EnumNames<RaftNorm>::Get() {
  static const std::vector<std::pair<RaftNorm, std::string>> names = {{RaftNorm::kAuto, "auto"},
                                                                      {RaftNorm::kBatch, "batch"},
                                                                      {RaftNorm::kGroup, "group"},
                                                                      {RaftNorm::kInstance, "instance"},
                                                                      {RaftNorm::kNone, "none"}};
  return names;
}

const std::vector<std::pair<RaftSwitch, std::string>>& EnumNames<RaftSwitch>::Get() {
  static const std::vector<std::pair<RaftSwitch, std::string>> names = {
      {RaftSwitch::kAuto, "auto"}, {RaftSwitch::kTrue, "true"}, {RaftSwitch::kFalse, "false"}};
  return names;
}

const std::vector<std::pair<RaftPrecision, std::string>>& EnumNames<RaftPrecision>::Get() {
  static const std::vector<std::pair<RaftPrecision, std::string>> names = {{RaftPrecision::kFloat32, "float32"},
                                                                           {RaftPrecision::kBFloat16, "bfloat16"}};
  return names;
}

RaftModelConfig RaftPresetConfig(RaftPreset preset) {
  RaftModelConfig c;  // the official defaults: demo.py / evaluate_stereo.py arguments
  if (preset == RaftPreset::kRealtime) {
    // README: --shared_backbone --n_downsample 3 --n_gru_layers 2 --slow_fast_gru --valid_iters 7
    c.shared_backbone = true;
    c.n_downsample = 3;
    c.n_gru_layers = 2;
    c.slow_fast_gru = true;
    c.iters = 7;
  }
  return c;
}

std::string RaftModelConfig::Describe() const {
  return fmt::format(
      "shared_backbone={} n_downsample={} n_gru_layers={} slow_fast_gru={} hidden_dims=[{},{},{}] corr_levels={} "
      "corr_radius={} context_norm={} iters={} precision={}",
      shared_backbone, n_downsample, n_gru_layers, slow_fast_gru, hidden_dims[0], hidden_dims[1], hidden_dims[2],
      corr_levels, corr_radius, EnumToString(context_norm), iters, EnumToString(precision));
}

}  // namespace confmap
