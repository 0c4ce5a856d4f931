// RAFT-Stereo (Lipson, Teed, Deng, 3DV 2021) as a StereoMatcher, run natively on libtorch and loading
// the official checkpoints. Owns: the network configuration (official options and the release presets),
// reading and checking a checkpoint, inference with the official padding and normalisation, and handing
// back disparity plus the network's own left/right feature maps for the cosine confidence.
// Does not own: the confidence or depth (confidence.h, depth.h). This header is free of libtorch: only
// the raft_*.cc files of the confmap_raft library see it, and without libtorch the factories throw.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "confmap/core/options.h"
#include "confmap/core/npy.h"
#include "confmap/stereo/stereo_matcher.h"

namespace confmap {

// The official release configurations: "default" (raftstereo-middlebury/eth3d/sceneflow .pth) and
// "realtime" (raftstereo-realtime.pth); "auto" picks realtime when the checkpoint has a shared backbone.
enum class RaftPreset { kAuto, kDefault, kRealtime };
// Normalisation of the context encoder (official --context_norm).
enum class RaftNorm { kAuto, kBatch, kGroup, kInstance, kNone };
// A yes/no option that can also be left to the preset or the checkpoint.
enum class RaftSwitch { kAuto, kTrue, kFalse };
// The convolutions' arithmetic: float32 as the official test mode, or bfloat16, the CPU's
// counterpart of the official --mixed_precision that the real-time release is run with (the
// accumulation stays float32; everything between the convolutions is float32).
enum class RaftPrecision { kFloat32, kBFloat16 };

template <>
struct EnumNames<RaftPreset> {
  static const std::vector<std::pair<RaftPreset, std::string>>& Get();
};
template <>
struct EnumNames<RaftNorm> {
  static const std::vector<std::pair<RaftNorm, std::string>>& Get();
};
template <>
struct EnumNames<RaftSwitch> {
  static const std::vector<std::pair<RaftSwitch, std::string>>& Get();
};
template <>
struct EnumNames<RaftPrecision> {
  static const std::vector<std::pair<RaftPrecision, std::string>>& Get();
};

// The architecture, with the official option names. hidden_dims are in the official order: [0] the
// 1/2^(n+2) GRU, [1] the 1/2^(n+1) GRU, [2] the 1/2^n GRU (n = n_downsample).
struct RaftModelConfig {
  bool shared_backbone = false;
  int n_downsample = 2;
  int n_gru_layers = 3;
  bool slow_fast_gru = false;
  std::array<int, 3> hidden_dims = {128, 128, 128};
  int corr_levels = 4;
  int corr_radius = 4;
  RaftNorm context_norm = RaftNorm::kBatch;  // never kAuto here
  int iters = 32;
  RaftPrecision precision = RaftPrecision::kFloat32;

  int Stride() const { return 1 << n_downsample; }
  std::string Describe() const;  // one line, official option names
};

// The configuration of a preset (kAuto gives kDefault's).
RaftModelConfig RaftPresetConfig(RaftPreset preset);

// What a user configures. Everything the checkpoint's shapes determine (backbone, n_downsample,
// n_gru_layers, hidden_dims, context norm, corr_levels·(2·corr_radius+1)) is read from it; a preset or
// an explicit value is checked against it, and a mismatch names every missing, extra or mis-shaped tensor.
struct RaftOptions {
  std::string weights;                          // the checkpoint (.pth, as the official training saves it)
  RaftPreset config = RaftPreset::kAuto;        // the preset the values below start from
  int iters = 0;                                // GRU iterations; 0 = the preset's (32 default, 7 realtime)
  int n_downsample = 0;                         // 0 = from the checkpoint
  int n_gru_layers = 0;                         // 0 = from the checkpoint
  int corr_levels = 0;                          // 0 = the preset's (4)
  int corr_radius = 0;                          // 0 = the preset's (4)
  RaftSwitch shared_backbone = RaftSwitch::kAuto;  // auto = from the checkpoint
  RaftSwitch slow_fast_gru = RaftSwitch::kAuto;    // auto = the preset's (realtime: true)
  RaftNorm context_norm = RaftNorm::kAuto;         // auto = from the checkpoint (instance if it has no norm tensors)
  bool save_network_outputs = false;               // keep the raw flow and feature maps of the last frame
  // float32, or bfloat16 convolutions (float32 accumulation): faster only where the CPU has
  // AVX512-BF16 (docs/benchmarks.md has the speed and the error against float32)
  RaftPrecision precision = RaftPrecision::kFloat32;
};

template <class V>
void VisitFields(V& v, RaftOptions& o) {
  v("weights", o.weights);
  v("config", o.config);
  v("iters", o.iters);
  v("n_downsample", o.n_downsample);
  v("n_gru_layers", o.n_gru_layers);
  v("corr_levels", o.corr_levels);
  v("corr_radius", o.corr_radius);
  v("shared_backbone", o.shared_backbone);
  v("slow_fast_gru", o.slow_fast_gru);
  v("context_norm", o.context_norm);
  v("save_network_outputs", o.save_network_outputs);
  v("precision", o.precision);
}

// The network's raw outputs for one pair, as the official code returns them (test mode).
struct RaftOutputs {
  NpyArray flow;         // [1,1,H,W] full-resolution x-flow of the input size (padding removed); disparity = −flow
  NpyArray flow_lowres;  // [1,2,h,w] coords1 − coords0 at 1/2^n_downsample of the padded size
  NpyArray fmap_left;    // [1,C,h,w] feature maps that feed the correlation (padded size)
  NpyArray fmap_right;
  std::array<int, 4> pad = {0, 0, 0, 0};  // replicate padding left, right, top, bottom (pixels)
};

class RaftMatcher : public StereoMatcher {
 public:
  // Fills disparity (= −flow, full resolution), the feature maps (stride 2^n_downsample, realigned
  // to the unpadded image grid by the padding offset) and, when asked for, disparity_right from the
  // mirrored pair (a second network pass).
  using StereoMatcher::Match;
  std::string Name() const override { return "raft"; }
  virtual const RaftModelConfig& config() const = 0;
  // The network on one pair (8-bit grey or BGR), padded to a multiple of 32 as the official demo does.
  virtual RaftOutputs Infer(const cv::Mat& left, const cv::Mat& right) const = 0;
  // The raw outputs of the last Match when options.save_network_outputs, else empty arrays.
  virtual const RaftOutputs& last_outputs() const = 0;
};

// Whether this build has the RAFT backend (confmap built with libtorch).
bool RaftAvailable();

// Loads options.weights and builds the matcher. compute_right: also return disparity_right.
// threads > 0 sets libtorch's intra-op thread count. Throws confmap::Error naming the file and every
// missing, extra or mis-shaped tensor; without libtorch, "confmap was built without libtorch: ...".
std::unique_ptr<RaftMatcher> MakeRaftMatcher(const RaftOptions& options, bool compute_right, int threads);

// A network with random weights from `seed` (tests, benchmarks): same seed, same weights.
std::unique_ptr<RaftMatcher> MakeRandomRaftMatcher(const RaftModelConfig& config, uint64_t seed, int threads);

}  // namespace confmap
