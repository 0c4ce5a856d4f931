// RAFT-Stereo inference on libtorch (ATen only, no torch::nn): the architecture of the official
// implementation (princeton-vl/RAFT-Stereo, core/), the checks of a state dict against it, and the
// RaftMatcher built on it. Written as functions over named tensors, so the names and shapes the
// official state dict uses are the single description of the model (ExpectedTensors).
#include <malloc.h>

#include <cmath>
#include <cstring>
#include <map>
#include <unordered_map>

#include <Eigen/Core>
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <ATen/core/grad_mode.h>
#include <c10/core/InferenceMode.h>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/timer.h"
#include "confmap/stereo/raft/raft_matcher.h"
#include "confmap/stereo/raft/raft_network.h"

namespace confmap {
namespace raft {
namespace {

// ---------------------------------------------------------------------------------------------
// The state dict the official model has for a configuration.

struct TensorSpec {
  std::string name;
  std::vector<int64_t> shape;
  bool integer = false;  // num_batches_tracked (int64)
};

class SpecBuilder {
 public:
  std::vector<TensorSpec> specs;

  void Conv(const std::string& p, int64_t out, int64_t in, int64_t k) {
    specs.push_back({p + ".weight", {out, in, k, k}});
    specs.push_back({p + ".bias", {out}});
  }
  void Norm(const std::string& p, RaftNorm norm, int64_t ch) {
    if (norm == RaftNorm::kBatch || norm == RaftNorm::kGroup) {
      specs.push_back({p + ".weight", {ch}});
      specs.push_back({p + ".bias", {ch}});
    }
    if (norm == RaftNorm::kBatch) {
      specs.push_back({p + ".running_mean", {ch}});
      specs.push_back({p + ".running_var", {ch}});
      specs.push_back({p + ".num_batches_tracked", {}, true});
    }
  }
  // extractor.py ResidualBlock; norm3 is registered twice (as itself and as downsample[1]).
  void Residual(const std::string& p, int64_t in, int64_t planes, RaftNorm norm, int stride) {
    Conv(p + ".conv1", planes, in, 3);
    Conv(p + ".conv2", planes, planes, 3);
    Norm(p + ".norm1", norm, planes);
    Norm(p + ".norm2", norm, planes);
    if (stride != 1 || in != planes) {
      Norm(p + ".norm3", norm, planes);
      Conv(p + ".downsample.0", planes, in, 1);
      Norm(p + ".downsample.1", norm, planes);
    }
  }
  void Layer(const std::string& p, int64_t in, int64_t dim, RaftNorm norm, int stride) {
    Residual(p + ".0", in, dim, norm, stride);
    Residual(p + ".1", dim, dim, norm, 1);
  }
  // The stem and layers 1-3 shared by BasicEncoder and MultiBasicEncoder.
  void Trunk(const std::string& p, RaftNorm norm, int nd) {
    Norm(p + ".norm1", norm, 64);
    Conv(p + ".conv1", 64, 3, 7);
    Layer(p + ".layer1", 64, 64, norm, 1);
    Layer(p + ".layer2", 64, 96, norm, 1 + (nd > 1));
    Layer(p + ".layer3", 96, 128, norm, 1 + (nd > 0));
  }
};

std::vector<TensorSpec> ExpectedTensors(const RaftModelConfig& c) {
  SpecBuilder b;
  const auto& hd = c.hidden_dims;
  const int n = c.n_gru_layers;
  // MultiBasicEncoder(output_dim=[hidden_dims, context_dims]) always builds every level.
  b.Trunk("cnet", c.context_norm, c.n_downsample);
  b.Layer("cnet.layer4", 128, 128, c.context_norm, 2);
  b.Layer("cnet.layer5", 128, 128, c.context_norm, 2);
  for (int j = 0; j < 2; ++j) {
    b.Residual("cnet.outputs08." + std::to_string(j) + ".0", 128, 128, c.context_norm, 1);
    b.Conv("cnet.outputs08." + std::to_string(j) + ".1", hd[2], 128, 3);
  }
  for (int j = 0; j < 2; ++j) {
    b.Residual("cnet.outputs16." + std::to_string(j) + ".0", 128, 128, c.context_norm, 1);
    b.Conv("cnet.outputs16." + std::to_string(j) + ".1", hd[1], 128, 3);
  }
  for (int j = 0; j < 2; ++j) b.Conv("cnet.outputs32." + std::to_string(j), hd[0], 128, 3);
  // update.py BasicMultiUpdateBlock
  b.Conv("update_block.encoder.convc1", 64, c.corr_levels * (2 * c.corr_radius + 1), 1);
  b.Conv("update_block.encoder.convc2", 64, 64, 3);
  b.Conv("update_block.encoder.convf1", 64, 2, 7);
  b.Conv("update_block.encoder.convf2", 64, 64, 3);
  b.Conv("update_block.encoder.conv", 126, 128, 3);
  const int64_t in08 = 128 + hd[1] * (n > 1), in16 = hd[0] * (n == 3) + hd[2], in32 = hd[1];
  for (const char* g : {"convz", "convr", "convq"}) b.Conv(std::string("update_block.gru08.") + g, hd[2], hd[2] + in08, 3);
  for (const char* g : {"convz", "convr", "convq"}) b.Conv(std::string("update_block.gru16.") + g, hd[1], hd[1] + in16, 3);
  for (const char* g : {"convz", "convr", "convq"}) b.Conv(std::string("update_block.gru32.") + g, hd[0], hd[0] + in32, 3);
  b.Conv("update_block.flow_head.conv1", 256, hd[2], 3);
  b.Conv("update_block.flow_head.conv2", 2, 256, 3);
  const int64_t factor = c.Stride();
  b.Conv("update_block.mask.0", 256, hd[2], 3);
  b.Conv("update_block.mask.2", factor * factor * 9, 256, 1);
  for (int i = 0; i < n; ++i) b.Conv("context_zqr_convs." + std::to_string(i), hd[i] * 3, hd[i], 3);
  if (c.shared_backbone) {
    b.Residual("conv2.0", 128, 128, RaftNorm::kInstance, 1);
    b.Conv("conv2.1", 256, 128, 3);
  } else {
    b.Trunk("fnet", RaftNorm::kInstance, c.n_downsample);
    b.Conv("fnet.conv2", 256, 128, 1);
  }
  return b.specs;
}

std::string ShapeText(at::IntArrayRef shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

std::string ListText(const std::vector<std::string>& items) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(items.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + items[i];
  if (items.size() > shown) s += fmt::format(", ... ({} more)", items.size() - shown);
  return s;
}

// Checks the checkpoint holds exactly the tensors of `config`; returns them by name as float32
// (num_batches_tracked as int64).
std::unordered_map<std::string, at::Tensor> CheckStateDict(const std::string& path, const StateDict& state,
                                                           const RaftModelConfig& config) {
  std::unordered_map<std::string, const at::Tensor*> have;
  for (const auto& [name, t] : state) have[name] = &t;
  std::vector<std::string> missing, extra, misshaped;
  std::unordered_map<std::string, bool> expected;
  std::unordered_map<std::string, at::Tensor> out;
  for (const TensorSpec& spec : ExpectedTensors(config)) {
    expected[spec.name] = true;
    auto it = have.find(spec.name);
    if (it == have.end()) {
      missing.push_back(spec.name + " " + ShapeText(spec.shape));
      continue;
    }
    const at::Tensor& t = *it->second;
    const bool integer = !at::isFloatingType(t.scalar_type());
    if (!t.sizes().equals(spec.shape) || integer != spec.integer) {
      misshaped.push_back(fmt::format("{} {}{} (expected {}{})", spec.name, ShapeText(t.sizes()),
                                      integer ? " int" : "", ShapeText(spec.shape), spec.integer ? " int" : ""));
      continue;
    }
    out[spec.name] = integer ? t.to(at::kLong).contiguous() : t.to(at::kFloat).contiguous();
  }
  for (const auto& [name, t] : state)
    if (!expected.count(name)) extra.push_back(name + " " + ShapeText(t.sizes()));
  if (!missing.empty() || !extra.empty() || !misshaped.empty()) {
    std::string msg = fmt::format("{}: the checkpoint does not match RAFT-Stereo with {}", path, config.Describe());
    if (!missing.empty()) msg += fmt::format("; {} missing: {}", missing.size(), ListText(missing));
    if (!extra.empty()) msg += fmt::format("; {} extra: {}", extra.size(), ListText(extra));
    if (!misshaped.empty()) msg += fmt::format("; {} mis-shaped: {}", misshaped.size(), ListText(misshaped));
    msg += " (check --raft-config and the architecture options)";
    throw Error(msg);
  }
  return out;
}

const at::Tensor* Find(const StateDict& state, const std::string& name) {
  for (const auto& [n, t] : state)
    if (n == name) return &t;
  return nullptr;
}

// The configuration: explicit options over the preset, the preset over what the shapes say (auto).
RaftModelConfig ResolveConfig(const RaftOptions& o, const StateDict& state) {
  const at::Tensor* zqr0 = Find(state, "context_zqr_convs.0.weight");
  const bool shared_in_ckpt = Find(state, "conv2.1.weight") != nullptr;
  const bool shared = o.shared_backbone == RaftSwitch::kAuto ? shared_in_ckpt : o.shared_backbone == RaftSwitch::kTrue;
  RaftPreset preset = o.config;
  if (preset == RaftPreset::kAuto) preset = shared ? RaftPreset::kRealtime : RaftPreset::kDefault;
  RaftModelConfig c = RaftPresetConfig(preset);
  if (o.config == RaftPreset::kAuto) {
    c.shared_backbone = shared_in_ckpt;
    if (zqr0 != nullptr) {
      int n = 0;
      while (Find(state, "context_zqr_convs." + std::to_string(n) + ".weight")) ++n;
      c.n_gru_layers = n;
    }
    const char* grus[3] = {"update_block.gru32.convz.weight", "update_block.gru16.convz.weight",
                           "update_block.gru08.convz.weight"};
    for (int i = 0; i < 3; ++i)
      if (const at::Tensor* t = Find(state, grus[i]); t && t->dim() == 4) c.hidden_dims[i] = static_cast<int>(t->size(0));
    if (const at::Tensor* t = Find(state, "update_block.mask.2.weight"); t && t->dim() == 4) {
      const int64_t f2 = t->size(0) / 9;
      for (int nd = 0; nd <= 6; ++nd)
        if ((int64_t{1} << (2 * nd)) == f2 && f2 * 9 == t->size(0)) c.n_downsample = nd;
    }
    if (Find(state, "cnet.norm1.running_mean"))
      c.context_norm = RaftNorm::kBatch;
    else if (Find(state, "cnet.norm1.weight"))
      c.context_norm = RaftNorm::kGroup;
    else
      c.context_norm = RaftNorm::kInstance;
  }
  if (o.shared_backbone != RaftSwitch::kAuto) c.shared_backbone = shared;
  if (o.slow_fast_gru != RaftSwitch::kAuto) c.slow_fast_gru = o.slow_fast_gru == RaftSwitch::kTrue;
  if (o.n_downsample > 0) c.n_downsample = o.n_downsample;
  if (o.n_gru_layers > 0) c.n_gru_layers = o.n_gru_layers;
  if (o.context_norm != RaftNorm::kAuto) c.context_norm = o.context_norm;
  if (o.iters > 0) c.iters = o.iters;
  c.precision = o.precision;
  if (o.corr_levels > 0) c.corr_levels = o.corr_levels;
  if (o.corr_radius > 0) c.corr_radius = o.corr_radius;
  // One of corr_levels / corr_radius given: the other from the checkpoint's motion encoder.
  if (const at::Tensor* t = Find(state, "update_block.encoder.convc1.weight"); t && t->dim() == 4) {
    const int64_t planes = t->size(1);
    if (o.corr_levels > 0 && o.corr_radius <= 0 && planes % c.corr_levels == 0 && (planes / c.corr_levels) % 2 == 1)
      c.corr_radius = static_cast<int>((planes / c.corr_levels - 1) / 2);
    if (o.corr_radius > 0 && o.corr_levels <= 0 && planes % (2 * c.corr_radius + 1) == 0)
      c.corr_levels = static_cast<int>(planes / (2 * c.corr_radius + 1));
  }
  return c;
}

void ValidateConfig(const RaftModelConfig& c) {
  if (c.n_downsample < 0 || c.n_downsample > 3) Fail("raft: n_downsample must be 0..3, got {}", c.n_downsample);
  if (c.n_gru_layers < 1 || c.n_gru_layers > 3) Fail("raft: n_gru_layers must be 1..3, got {}", c.n_gru_layers);
  if (c.corr_levels < 1) Fail("raft: corr_levels must be at least 1, got {}", c.corr_levels);
  if (c.corr_radius < 0) Fail("raft: corr_radius must be at least 0, got {}", c.corr_radius);
  if (c.iters < 1) Fail("raft: iters must be at least 1, got {}", c.iters);
  if (c.context_norm == RaftNorm::kAuto) Fail("internal: raft context_norm unresolved");
  // context_zqr_convs[0] reads the 1/2^n context (hidden_dims[2] channels) but is built for hidden_dims[0].
  if (c.n_gru_layers > 0 && c.hidden_dims[0] != c.hidden_dims[2])
    Fail("raft: hidden_dims[0] and hidden_dims[2] must be equal (the official model needs it), got {} and {}",
         c.hidden_dims[0], c.hidden_dims[2]);
}

// ---------------------------------------------------------------------------------------------
// The network.

class Network {
 public:
  Network(RaftModelConfig config, std::unordered_map<std::string, at::Tensor> weights)
      : c_(std::move(config)), w_(std::move(weights)) {
    // The GRUs' z and r convolutions read the same input: one convolution with both filter banks.
    for (const char* g : {"update_block.gru08", "update_block.gru16", "update_block.gru32"}) {
      const std::string p = g;
      w_[p + ".convzr.weight"] = at::cat({W(p + ".convz.weight"), W(p + ".convr.weight")}, 0).contiguous();
      w_[p + ".convzr.bias"] = at::cat({W(p + ".convz.bias"), W(p + ".convr.bias")}, 0).contiguous();
    }
    // In test mode a batch norm is a per-channel scale and shift: folded into the convolution
    // before it (X.normK follows X.convK, X.norm3 the shortcut's X.downsample.0), it costs no pass
    // over the activations of its own.
    if (c_.context_norm == RaftNorm::kBatch) {
      std::vector<std::string> norms;
      for (const auto& [name, w] : w_)
        if (name.size() > 13 && name.compare(name.size() - 13, 13, ".running_mean") == 0)
          norms.push_back(name.substr(0, name.size() - 13));
      for (const std::string& norm : norms) {
        if (norm.find(".downsample.") != std::string::npos) continue;  // norm3 under its other name
        const std::size_t dot = norm.rfind('.');
        const std::string block = norm.substr(0, dot), which = norm.substr(dot + 1);
        const std::string conv = block + (which == "norm3" ? ".downsample.0" : ".conv" + which.substr(4));
        if (!Has(conv + ".weight")) Fail("internal: raft batch norm {} has no convolution {}", norm, conv);
        const at::Tensor scale = W(norm + ".weight") / at::sqrt(W(norm + ".running_var") + 1e-5);
        w_[conv + ".weight"] = W(conv + ".weight") * scale.view({-1, 1, 1, 1});
        w_[conv + ".bias"] = (W(conv + ".bias") - W(norm + ".running_mean")) * scale + W(norm + ".bias");
      }
      batch_norm_folded_ = true;
    }
    // Filters in the activations' channels-last order, so no convolution converts them per call.
    for (auto& [name, w] : w_)
      if (w.dim() == 4) w = w.contiguous(at::MemoryFormat::ChannelsLast);
    if (c_.precision == RaftPrecision::kBFloat16)
      for (const auto& [name, w] : w_)
        if (w.dim() == 4) {
          const std::string p = name.substr(0, name.size() - 7);  // without ".weight"
          bf16_[p] = {w.to(at::kBFloat16), W(p + ".bias").to(at::kBFloat16)};
        }
  }

  const RaftModelConfig& config() const { return c_; }

  struct Result {
    at::Tensor flow_up;      // [1,1,Hp,Wp]
    at::Tensor flow_lowres;  // [1,2,h,w]
    at::Tensor fmap1, fmap2;
    double features_ms = 0;
  };

  // image1, image2: [1,3,H,W] float 0..255, H and W multiples of 2^(n_downsample+? ) (padded by the caller).
  Result Forward(at::Tensor image1, at::Tensor image2) const {
    Timer timer;
    // Channels-last (NHWC) activations: oneDNN's convolutions read and write them as they are,
    // where NCHW ones are reordered to its blocked layout and back around every convolution.
    image1 = (2 * (image1 / 255.0) - 1.0).contiguous(at::MemoryFormat::ChannelsLast);
    image2 = (2 * (image2 / 255.0) - 1.0).contiguous(at::MemoryFormat::ChannelsLast);
    const int n = c_.n_gru_layers;
    std::vector<std::array<at::Tensor, 2>> cnet;  // per GRU level: (hidden, context) outputs
    Result r;
    if (c_.shared_backbone) {
      at::Tensor v = Trunk(at::cat({image1, image2}, 0), "cnet", c_.context_norm);
      cnet = ContextHeads(v.narrow(0, 0, 1));
      at::Tensor f = Conv(Residual(v, "conv2.0", RaftNorm::kInstance, 1), "conv2.1");
      r.fmap1 = f.narrow(0, 0, 1).contiguous();
      r.fmap2 = f.narrow(0, 1, 1).contiguous();
    } else {
      cnet = ContextHeads(Trunk(image1, "cnet", c_.context_norm));
      at::Tensor f = Conv(Trunk(at::cat({image1, image2}, 0), "fnet", RaftNorm::kInstance), "fnet.conv2");
      r.fmap1 = f.narrow(0, 0, 1).contiguous();
      r.fmap2 = f.narrow(0, 1, 1).contiguous();
    }
    r.features_ms = timer.Seconds() * 1e3;
    std::vector<at::Tensor> net(3);
    std::vector<std::array<at::Tensor, 3>> inp(3);
    for (int i = 0; i < n; ++i) {
      net[i] = at::tanh(cnet[i][0]);
      const at::Tensor zqr = Conv(at::relu(cnet[i][1]), "context_zqr_convs." + std::to_string(i));
      auto parts = zqr.chunk(3, 1);
      inp[i] = {parts[0], parts[1], parts[2]};
    }

    const std::vector<at::Tensor> pyramid = CorrPyramid(r.fmap1, r.fmap2);
    const int64_t h = net[0].size(2), w = net[0].size(3);
    const at::Tensor coords0 = CoordsGrid(h, w);
    at::Tensor coords1 = coords0.clone();
    at::Tensor mask;
    for (int itr = 0; itr < c_.iters; ++itr) {
      const at::Tensor corr = CorrLookup(pyramid, coords1);
      const at::Tensor flow = coords1 - coords0;
      if (n == 3 && c_.slow_fast_gru) Update(net, inp, {}, {}, true, false, false);
      if (n >= 2 && c_.slow_fast_gru) Update(net, inp, {}, {}, n == 3, true, false);
      Update(net, inp, corr, flow, n == 3, n >= 2, true);
      at::Tensor delta = Conv(at::relu(Conv(net[0], "update_block.flow_head.conv1")), "update_block.flow_head.conv2");
      delta.select(1, 1).zero_();  // stereo: project the update onto the epipolar line
      coords1 = coords1 + delta;
    }
    // The official model computes the mask every iteration but uses only the last one in test mode.
    mask = 0.25 * Conv(at::relu(Conv(net[0], "update_block.mask.0")), "update_block.mask.2");
    r.flow_lowres = coords1 - coords0;
    r.flow_up = UpsampleFlow(r.flow_lowres.narrow(1, 0, 1), mask);
    return r;
  }

 private:
  const at::Tensor& W(const std::string& name) const {
    auto it = w_.find(name);
    if (it == w_.end()) throw Error("internal: raft weight " + name + " missing");
    return it->second;
  }
  bool Has(const std::string& name) const { return w_.count(name) > 0; }

  at::Tensor Conv(const at::Tensor& x, const std::string& p, int64_t stride = 1) const {
    const at::Tensor& weight = W(p + ".weight");
    const int64_t k = weight.size(2);
    if (c_.precision == RaftPrecision::kBFloat16) {
      const auto& [w, b] = bf16_.at(p);
      return at::conv2d(x.to(at::kBFloat16), w, b, {stride, stride}, {k / 2, k / 2}).to(at::kFloat);
    }
    return at::conv2d(x, weight, W(p + ".bias"), {stride, stride}, {k / 2, k / 2});
  }

  at::Tensor Norm(const at::Tensor& x, const std::string& p, RaftNorm norm, int64_t groups) const {
    switch (norm) {
      case RaftNorm::kBatch:
        if (batch_norm_folded_) return x;
        return at::batch_norm(x, W(p + ".weight"), W(p + ".bias"), W(p + ".running_mean"), W(p + ".running_var"),
                              false, 0.1, 1e-5, true);
      case RaftNorm::kGroup:
        return at::group_norm(x, groups, W(p + ".weight"), W(p + ".bias"), 1e-5, true);
      case RaftNorm::kInstance:
        return at::instance_norm(x, {}, {}, {}, {}, true, 0.1, 1e-5, true);
      case RaftNorm::kNone:
      case RaftNorm::kAuto:
        break;
    }
    return x;
  }

  at::Tensor Residual(const at::Tensor& x, const std::string& p, RaftNorm norm, int64_t stride) const {
    const int64_t planes = W(p + ".conv1.weight").size(0);
    // Every tensor changed in place here is a fresh output of this block, never x.
    at::Tensor y = Norm(Conv(x, p + ".conv1", stride), p + ".norm1", norm, planes / 8).relu_();
    y = Norm(Conv(y, p + ".conv2"), p + ".norm2", norm, planes / 8).relu_();
    if (Has(p + ".downsample.0.weight"))
      return Norm(Conv(x, p + ".downsample.0", stride), p + ".norm3", norm, planes / 8).add_(y).relu_();
    return y.add_(x).relu_();
  }

  at::Tensor Layer(const at::Tensor& x, const std::string& p, RaftNorm norm, int64_t stride) const {
    return Residual(Residual(x, p + ".0", norm, stride), p + ".1", norm, 1);
  }

  at::Tensor Trunk(const at::Tensor& image, const std::string& p, RaftNorm norm) const {
    const int nd = c_.n_downsample;
    at::Tensor x = Norm(Conv(image, p + ".conv1", 1 + (nd > 2)), p + ".norm1", norm, 8).relu_();
    x = Layer(x, p + ".layer1", norm, 1);
    x = Layer(x, p + ".layer2", norm, 1 + (nd > 1));
    return Layer(x, p + ".layer3", norm, 1 + (nd > 0));
  }

  std::vector<std::array<at::Tensor, 2>> ContextHeads(const at::Tensor& x) const {
    const RaftNorm norm = c_.context_norm;
    auto head = [&](const at::Tensor& in, const std::string& level, int j) {
      const std::string p = "cnet.outputs" + level + "." + std::to_string(j);
      return Conv(Residual(in, p + ".0", norm, 1), p + ".1");
    };
    std::vector<std::array<at::Tensor, 2>> out;
    out.push_back({head(x, "08", 0), head(x, "08", 1)});
    if (c_.n_gru_layers == 1) return out;
    const at::Tensor y = Layer(x, "cnet.layer4", norm, 2);
    out.push_back({head(y, "16", 0), head(y, "16", 1)});
    if (c_.n_gru_layers == 2) return out;
    const at::Tensor z = Layer(y, "cnet.layer5", norm, 2);
    out.push_back({Conv(z, "cnet.outputs32.0"), Conv(z, "cnet.outputs32.1")});
    return out;
  }

  // corr.py CorrBlock1D: all-pairs correlation along each row, pooled along the last dimension.
  std::vector<at::Tensor> CorrPyramid(const at::Tensor& fmap1, const at::Tensor& fmap2) const {
    const int64_t B = fmap1.size(0), D = fmap1.size(1), H = fmap1.size(2), W1 = fmap1.size(3), W2 = fmap2.size(3);
    // einsum('aijk,aijh->ajkh') / sqrt(D), one W1×W2 product per row. Eigen rather than at::matmul:
    // Debian's libtorch calls the reference BLAS for it, ten times slower.
    const at::Tensor f1 = fmap1.permute({0, 2, 1, 3}).contiguous(), f2 = fmap2.permute({0, 2, 1, 3}).contiguous();
    at::Tensor corr = at::empty({B * H * W1, 1, 1, W2}, fmap1.options());
    const float* p1 = f1.data_ptr<float>();
    const float* p2 = f2.data_ptr<float>();
    float* pc = corr.data_ptr<float>();
    const float scale = 1.0f / std::sqrt(static_cast<float>(D));
    at::parallel_for(0, B * H, 1, [&](int64_t begin, int64_t end) {
      for (int64_t row = begin; row < end; ++row) {
        // Row `row` of f1 is D×W1 row-major, i.e. the column-major W1×D matrix A; likewise B (W2×D).
        const Eigen::Map<const Eigen::MatrixXf> a(p1 + row * D * W1, W1, D), b(p2 + row * D * W2, W2, D);
        Eigen::Map<Eigen::MatrixXf> c(pc + row * W1 * W2, W2, W1);  // corr[row] row-major W1×W2
        c.noalias() = scale * (b * a.transpose());
      }
    });
    std::vector<at::Tensor> pyramid = {corr};
    for (int i = 1; i < c_.corr_levels; ++i) {
      corr = at::avg_pool2d(corr, {1, 2}, {1, 2});
      pyramid.push_back(corr);
    }
    return pyramid;
  }

  // corr.py CorrBlock1D.__call__ in one pass: for each pixel and level, the 2r + 1 samples of its
  // correlation row around x/2^level, linear between neighbours and 0 outside the row (as
  // utils.py bilinear_sampler's grid_sample, align_corners, zero padding, on rows of height 1).
  // Out: [B, levels·(2r + 1), H, W], channel level·(2r + 1) + k for the offset k − r.
  at::Tensor CorrLookup(const std::vector<at::Tensor>& pyramid, const at::Tensor& coords) const {
    const int64_t r = c_.corr_radius, taps = 2 * r + 1, levels = c_.corr_levels;
    const int64_t B = coords.size(0), H = coords.size(2), Wd = coords.size(3), plane = H * Wd;
    const at::Tensor x = coords.narrow(1, 0, 1).contiguous();
    const float* px = x.data_ptr<float>();
    at::Tensor out = at::empty({B, levels * taps, H, Wd}, coords.options().memory_format(at::MemoryFormat::Contiguous));
    float* po = out.data_ptr<float>();
    std::vector<const float*> rows(levels);
    std::vector<int64_t> widths(levels);
    for (int64_t i = 0; i < levels; ++i) rows[i] = pyramid[i].data_ptr<float>(), widths[i] = pyramid[i].size(3);
    at::parallel_for(0, B * plane, 256, [&](int64_t begin, int64_t end) {
      for (int64_t p = begin; p < end; ++p) {
        const int64_t b = p / plane, pixel = p % plane;
        float* o = po + b * levels * taps * plane + pixel;
        for (int64_t i = 0; i < levels; ++i) {
          const int64_t w = widths[i];
          const float* row = rows[i] + p * w;
          const float centre = px[p] / static_cast<float>(int64_t{1} << i);
          for (int64_t k = 0; k < taps; ++k) {
            const float xs = centre + static_cast<float>(k - r);
            const float x0 = std::floor(xs), f = xs - x0;
            const int64_t i0 = static_cast<int64_t>(x0), i1 = i0 + 1;
            const float a = i0 >= 0 && i0 < w ? row[i0] : 0.0f, c = i1 >= 0 && i1 < w ? row[i1] : 0.0f;
            o[(i * taps + k) * plane] = (1.0f - f) * a + f * c;
          }
        }
      }
    });
    return out;
  }

  static at::Tensor CoordsGrid(int64_t h, int64_t w) {
    const auto opts = at::TensorOptions().dtype(at::kFloat);
    at::Tensor xs = at::arange(w, opts).view({1, w}).expand({h, w});
    at::Tensor ys = at::arange(h, opts).view({h, 1}).expand({h, w});
    return at::stack({xs, ys}, 0).unsqueeze(0).contiguous();
  }

  // update.py ConvGRU with the context terms cz, cr, cq precomputed.
  at::Tensor Gru(const std::string& p, const at::Tensor& h, const std::array<at::Tensor, 3>& c,
                 const std::vector<at::Tensor>& xs) const {
    const at::Tensor x = xs.size() == 1 ? xs[0] : at::cat(xs, 1);
    const at::Tensor hx = at::cat({h, x}, 1);
    const int64_t hd = h.size(1);
    const at::Tensor zr = Conv(hx, p + ".convzr");
    const at::Tensor z = at::sigmoid(zr.narrow(1, 0, hd) + c[0]);
    const at::Tensor rr = at::sigmoid(zr.narrow(1, hd, hd) + c[1]);
    const at::Tensor q = at::tanh(Conv(at::cat({rr * h, x}, 1), p + ".convq") + c[2]);
    return (1 - z) * h + z * q;
  }

  static at::Tensor Pool2x(const at::Tensor& x) { return at::avg_pool2d(x, {3, 3}, {2, 2}, {1, 1}); }
  static at::Tensor Interp(const at::Tensor& x, const at::Tensor& dest) {
    return at::upsample_bilinear2d(x, {dest.size(2), dest.size(3)}, true);
  }

  // update.py BasicMultiUpdateBlock without the heads (flow and mask are applied by the caller).
  void Update(std::vector<at::Tensor>& net, const std::vector<std::array<at::Tensor, 3>>& inp, const at::Tensor& corr,
              const at::Tensor& flow, bool iter32, bool iter16, bool iter08) const {
    const int n = c_.n_gru_layers;
    if (iter32) net[2] = Gru("update_block.gru32", net[2], inp[2], {Pool2x(net[1])});
    if (iter16) {
      if (n > 2)
        net[1] = Gru("update_block.gru16", net[1], inp[1], {Pool2x(net[0]), Interp(net[2], net[1])});
      else
        net[1] = Gru("update_block.gru16", net[1], inp[1], {Pool2x(net[0])});
    }
    if (iter08) {
      const at::Tensor motion = MotionEncoder(flow, corr);
      if (n > 1)
        net[0] = Gru("update_block.gru08", net[0], inp[0], {motion, Interp(net[1], net[0])});
      else
        net[0] = Gru("update_block.gru08", net[0], inp[0], {motion});
    }
  }

  at::Tensor MotionEncoder(const at::Tensor& flow, const at::Tensor& corr) const {
    const std::string p = "update_block.encoder.";
    at::Tensor cor = at::relu(Conv(corr, p + "convc1"));
    cor = at::relu(Conv(cor, p + "convc2"));
    at::Tensor flo = at::relu(Conv(flow, p + "convf1"));
    flo = at::relu(Conv(flo, p + "convf2"));
    const at::Tensor out = at::relu(Conv(at::cat({cor, flo}, 1), p + "conv"));
    return at::cat({out, flow}, 1);
  }

  // raft_stereo.py upsample_flow: convex combination of the 3×3 coarse neighbours.
  at::Tensor UpsampleFlow(const at::Tensor& flow, const at::Tensor& mask) const {
    const int64_t N = flow.size(0), D = flow.size(1), H = flow.size(2), Wd = flow.size(3);
    const int64_t f = c_.Stride();
    const at::Tensor m = at::softmax(mask.contiguous().view({N, 1, 9, f, f, H, Wd}), 2);
    at::Tensor up = at::im2col(f * flow, {3, 3}, {1, 1}, {1, 1}, {1, 1});
    up = up.view({N, D, 9, 1, 1, H, Wd});
    up = at::sum(m * up, 2);
    return up.permute({0, 1, 4, 2, 5, 3}).reshape({N, D, f * H, f * Wd});
  }

  RaftModelConfig c_;
  std::unordered_map<std::string, at::Tensor> w_;
  bool batch_norm_folded_ = false;  // every batch norm is part of its convolution's filters
  std::unordered_map<std::string, std::array<at::Tensor, 2>> bf16_;  // per convolution: filters and bias, bfloat16
};

// ---------------------------------------------------------------------------------------------
// The matcher.

// 8-bit grey or BGR → [1,3,H,W] float RGB 0..255, as the official demo feeds PIL images.
at::Tensor ImageTensor(const cv::Mat& image, const char* which) {
  if (image.empty()) Fail("raft: the {} image is empty", which);
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    Fail("raft: the {} image must be 8-bit grey or BGR, got depth {} with {} channels", which, image.depth(),
         image.channels());
  cv::Mat rgb;
  cv::cvtColor(image, rgb, image.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
  at::Tensor t = at::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, at::TensorOptions().dtype(at::kByte));
  return t.permute({2, 0, 1}).to(at::kFloat).unsqueeze(0).contiguous();
}

NpyArray ToNpy(const at::Tensor& t) {
  const at::Tensor c = t.to(at::kFloat).contiguous();
  NpyArray out;
  out.shape.assign(c.sizes().begin(), c.sizes().end());
  out.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return out;
}

class TorchRaftMatcher final : public RaftMatcher {
 public:
  TorchRaftMatcher(Network network, bool compute_right, int threads, bool keep_outputs)
      : net_(std::move(network)), compute_right_(compute_right), threads_(threads), keep_(keep_outputs) {
    // Activations are tens to hundreds of MB and are freed and reallocated by every layer. Above
    // glibc's mmap threshold (at most 32 MB) each one is a fresh mapping whose pages all fault in
    // again: a third of the inference time. Keeping such blocks in the heap lets them be reused.
    static const bool tuned = [] {
      mallopt(M_MMAP_THRESHOLD, 512 << 20);
      mallopt(M_TRIM_THRESHOLD, 1024 << 20);
      return true;
    }();
    (void)tuned;
  }

  const RaftModelConfig& config() const override { return net_.config(); }
  const RaftOutputs& last_outputs() const override { return last_; }

  RaftOutputs Infer(const cv::Mat& left, const cv::Mat& right) const override {
    const Run run = RunPair(left, right);
    RaftOutputs out;
    out.flow = ToNpy(run.flow);
    out.flow_lowres = ToNpy(run.result.flow_lowres);
    out.fmap_left = ToNpy(run.result.fmap1);
    out.fmap_right = ToNpy(run.result.fmap2);
    out.pad = run.pad;
    return out;
  }

  void Match(const cv::Mat& left, const cv::Mat& right, StereoMatch& out) const override {
    if (left.size() != right.size())
      Fail("raft: the right image is {}x{} but the left {}x{}", right.cols, right.rows, left.cols, left.rows);
    Timer timer;
    const Run run = RunPair(left, right);
    ToDisparity(run.flow, out.disparity, false);
    Timer features_timer;
    ToFeatureMap(run.result.fmap1, run.pad, left.size(), out.left_features);
    ToFeatureMap(run.result.fmap2, run.pad, left.size(), out.right_features);
    double features_ms = run.result.features_ms + features_timer.Seconds() * 1e3;
    if (keep_) {
      last_.flow = ToNpy(run.flow);
      last_.flow_lowres = ToNpy(run.result.flow_lowres);
      last_.fmap_left = ToNpy(run.result.fmap1);
      last_.fmap_right = ToNpy(run.result.fmap2);
      last_.pad = run.pad;
    }
    if (compute_right_) {
      // The mirrored pair (right flipped as the left view) gives the right view's disparity.
      cv::Mat left_m, right_m;
      cv::flip(right, left_m, 1);
      cv::flip(left, right_m, 1);
      const Run mirrored = RunPair(left_m, right_m);
      ToDisparity(mirrored.flow, out.disparity_right, true);
    } else {
      out.disparity_right.release();
    }
    out.features_ms = features_ms;
    out.matcher_ms = timer.Seconds() * 1e3;
  }

 private:
  struct Run {
    Network::Result result;
    at::Tensor flow;  // [1,1,H,W] unpadded
    std::array<int, 4> pad;
  };

  Run RunPair(const cv::Mat& left, const cv::Mat& right) const {
    if (left.size() != right.size() || left.type() != right.type())
      Fail("raft: the left and right images differ in size or type");
    if (threads_ > 0) at::set_num_threads(threads_);
    c10::InferenceMode guard;
    at::Tensor l = ImageTensor(left, "left"), r = ImageTensor(right, "right");
    // utils.py InputPadder(divis_by=32), 'sintel' mode: replicate, split evenly on both sides.
    const int H = left.rows, Wd = left.cols;
    const int ph = (((H / 32) + 1) * 32 - H) % 32, pw = (((Wd / 32) + 1) * 32 - Wd) % 32;
    Run run;
    run.pad = {pw / 2, pw - pw / 2, ph / 2, ph - ph / 2};
    if (ph || pw) {
      l = at::replication_pad2d(l, {run.pad[0], run.pad[1], run.pad[2], run.pad[3]});
      r = at::replication_pad2d(r, {run.pad[0], run.pad[1], run.pad[2], run.pad[3]});
    }
    run.result = net_.Forward(l, r);
    run.flow = run.result.flow_up.narrow(2, run.pad[2], H).narrow(3, run.pad[0], Wd).contiguous();
    return run;
  }

  static void ToDisparity(const at::Tensor& flow, cv::Mat& disparity, bool mirrored) {
    const int H = static_cast<int>(flow.size(2)), Wd = static_cast<int>(flow.size(3));
    disparity.create(H, Wd, CV_32F);
    const float* f = flow.data_ptr<float>();
    for (int y = 0; y < H; ++y) {
      float* row = disparity.ptr<float>(y);
      for (int x = 0; x < Wd; ++x) row[mirrored ? Wd - 1 - x : x] = -f[static_cast<std::size_t>(y) * Wd + x];
    }
  }

  // [1,C,h,w] on the padded grid → pixel-major FeatureMap whose pixel (i, j) describes image pixel
  // (s·j, s·i): the padding shifts the grid by (left, top) image pixels, so the map is resampled
  // bilinearly at ((s·j + left)/s, (s·i + top)/s) — an exact copy when the shift is a multiple of s.
  void ToFeatureMap(const at::Tensor& fmap, const std::array<int, 4>& pad, cv::Size image, FeatureMap& out) const {
    const int s = net_.config().Stride();
    const int C = static_cast<int>(fmap.size(1)), h = static_cast<int>(fmap.size(2)), w = static_cast<int>(fmap.size(3));
    const at::Tensor hwc = fmap[0].permute({1, 2, 0}).contiguous();
    const float* src = hwc.data_ptr<float>();
    const int rows = (image.height + s - 1) / s, cols = (image.width + s - 1) / s;
    out.channels = C;
    out.stride = s;
    out.data.create(rows, cols * C, CV_32F);
    auto axis = [](int k, int offset, int s, int n, int& i0, int& i1, float& t) {
      const float p = std::min(static_cast<float>(k * s + offset) / s, static_cast<float>(n - 1));
      i0 = static_cast<int>(std::floor(p));
      i1 = std::min(i0 + 1, n - 1);
      t = p - i0;
    };
    at::parallel_for(0, rows, 1, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        int y0, y1, x0, x1;
        float ty, tx;
        axis(static_cast<int>(i), pad[2], s, h, y0, y1, ty);
        float* dst = out.data.ptr<float>(static_cast<int>(i));
        for (int j = 0; j < cols; ++j, dst += C) {
          axis(j, pad[0], s, w, x0, x1, tx);
          const float* a = src + (static_cast<std::size_t>(y0) * w + x0) * C;
          const float* b = src + (static_cast<std::size_t>(y0) * w + x1) * C;
          const float* c = src + (static_cast<std::size_t>(y1) * w + x0) * C;
          const float* d = src + (static_cast<std::size_t>(y1) * w + x1) * C;
          const float wa = (1 - ty) * (1 - tx), wb = (1 - ty) * tx, wc = ty * (1 - tx), wd = ty * tx;
          if (wb == 0 && wc == 0 && wd == 0)
            std::copy(a, a + C, dst);
          else
            for (int k = 0; k < C; ++k) dst[k] = wa * a[k] + wb * b[k] + wc * c[k] + wd * d[k];
        }
      }
    });
  }

  Network net_;
  bool compute_right_;
  int threads_;
  bool keep_;
  mutable RaftOutputs last_;
};

std::unordered_map<std::string, at::Tensor> RandomWeights(const RaftModelConfig& config, uint64_t seed) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  std::unordered_map<std::string, at::Tensor> out;
  const auto f32 = at::TensorOptions().dtype(at::kFloat);
  for (const TensorSpec& spec : ExpectedTensors(config)) {
    const std::string& n = spec.name;
    auto ends = [&](const char* suffix) {
      const std::size_t k = std::strlen(suffix);
      return n.size() >= k && n.compare(n.size() - k, k, suffix) == 0;
    };
    at::Tensor t;
    if (spec.integer) {
      t = at::zeros(spec.shape, at::TensorOptions().dtype(at::kLong));
    } else if (spec.shape.size() == 4) {  // kaiming normal, fan_out, as the official initialisation
      const double fan_out = static_cast<double>(spec.shape[0] * spec.shape[2] * spec.shape[3]);
      t = at::normal(0.0, std::sqrt(2.0 / fan_out), spec.shape, gen, f32);
    } else if (ends("running_var")) {
      t = at::rand(spec.shape, gen, f32) + 0.5;
    } else if (ends("running_mean")) {
      t = 0.1 * at::randn(spec.shape, gen, f32);
    } else if (ends(".weight")) {  // a norm's scale
      t = 1 + 0.1 * at::randn(spec.shape, gen, f32);
    } else {
      t = 0.05 * at::randn(spec.shape, gen, f32);
    }
    out[n] = t.contiguous();
  }
  return out;
}

}  // namespace
}  // namespace raft

bool RaftAvailable() { return true; }

std::unique_ptr<RaftMatcher> MakeRaftMatcher(const RaftOptions& options, bool compute_right, int threads) {
  if (options.weights.empty())
    Fail("raft: no checkpoint given (--weights FILE.pth, or stereo.raft.weights in the config)");
  const raft::StateDict state = raft::LoadCheckpoint(options.weights);
  const RaftModelConfig config = raft::ResolveConfig(options, state);
  raft::ValidateConfig(config);
  auto weights = raft::CheckStateDict(options.weights, state, config);
  return std::make_unique<raft::TorchRaftMatcher>(raft::Network(config, std::move(weights)), compute_right, threads,
                                                   options.save_network_outputs);
}

std::unique_ptr<RaftMatcher> MakeRandomRaftMatcher(const RaftModelConfig& config, uint64_t seed, int threads) {
  raft::ValidateConfig(config);
  return std::make_unique<raft::TorchRaftMatcher>(raft::Network(config, raft::RandomWeights(config, seed)), false,
                                                   threads, true);
}

}  // namespace confmap
