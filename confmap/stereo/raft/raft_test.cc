#include "confmap/stereo/raft/raft_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/npy.h"
#include "confmap/stereo/confidence.h"
#include "confmap/stereo/stereo.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "'" << (part) << "' not in: " << (text)

#ifndef CONFMAP_RAFT_REFERENCE_DIR
#define CONFMAP_RAFT_REFERENCE_DIR ""
#endif

// The environment variable of that name overrides the folder CMake was given.
const std::string kReference = std::getenv("CONFMAP_RAFT_REFERENCE_DIR") && *std::getenv("CONFMAP_RAFT_REFERENCE_DIR")
                                   ? std::getenv("CONFMAP_RAFT_REFERENCE_DIR")
                                   : CONFMAP_RAFT_REFERENCE_DIR;

// The official outputs (../shared/raft_stereo/README.md) are only where the folder is.
#define REQUIRE_REFERENCE()                                                                                     \
  do {                                                                                                          \
    if (!RaftAvailable()) GTEST_SKIP() << "confmap was built without libtorch";                                 \
    if (!fs::is_regular_file(kReference + "/ckpt_realtime.pth"))                                                \
      GTEST_SKIP() << "RAFT-Stereo reference folder " << kReference                                             \
                   << " is absent (set CONFMAP_RAFT_REFERENCE_DIR to the folder holding ckpt_realtime.pth)";    \
  } while (0)

#define REQUIRE_TORCH() \
  if (!RaftAvailable()) GTEST_SKIP() << "confmap was built without libtorch"

struct Diff {
  double max_abs = 0, max_ref = 0, max_rel = 0;  // max_rel: max |a − b| / max |b| over the array
  double mean_abs = 0;
};

Diff Compare(const NpyArray& got, const NpyArray& want) {
  EXPECT_EQ(got.shape, want.shape);
  Diff d;
  if (got.data.size() != want.data.size()) {
    d.max_abs = INFINITY;
    return d;
  }
  for (std::size_t i = 0; i < got.data.size(); ++i) {
    d.max_abs = std::max(d.max_abs, static_cast<double>(std::abs(got.data[i] - want.data[i])));
    d.max_ref = std::max(d.max_ref, static_cast<double>(std::abs(want.data[i])));
    d.mean_abs += std::abs(got.data[i] - want.data[i]) / static_cast<double>(got.data.size());
  }
  d.max_rel = d.max_ref > 0 ? d.max_abs / d.max_ref : d.max_abs;
  return d;
}

cv::Mat ReadPng(const std::string& name) {
  cv::Mat image = cv::imread(kReference + "/" + name, cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << name;
  return image;
}

std::unique_ptr<RaftMatcher> ReferenceMatcher(bool keep = false, RaftPrecision precision = RaftPrecision::kFloat32) {
  RaftOptions options;
  options.weights = kReference + "/ckpt_realtime.pth";
  options.save_network_outputs = keep;
  options.precision = precision;
  return MakeRaftMatcher(options, false, 2);
}

TEST(RaftStereo, LoadsTheOfficialCheckpointAndInfersTheRealtimeConfig) {
  REQUIRE_REFERENCE();
  const auto matcher = ReferenceMatcher();
  const RaftModelConfig& c = matcher->config();
  EXPECT_TRUE(c.shared_backbone);
  EXPECT_EQ(c.n_downsample, 3);
  EXPECT_EQ(c.n_gru_layers, 2);
  EXPECT_TRUE(c.slow_fast_gru);
  EXPECT_EQ(c.hidden_dims, (std::array<int, 3>{128, 128, 128}));
  EXPECT_EQ(c.corr_levels, 4);
  EXPECT_EQ(c.corr_radius, 4);
  EXPECT_EQ(c.context_norm, RaftNorm::kBatch);
  EXPECT_EQ(c.iters, 7);
}

TEST(RaftStereo, ReproducesTheOfficialRealtimeOutputs) {
  REQUIRE_REFERENCE();
  const auto matcher = ReferenceMatcher();
  const RaftOutputs out = matcher->Infer(ReadPng("left.png"), ReadPng("right.png"));
  EXPECT_EQ(out.pad, (std::array<int, 4>{0, 0, 0, 0}));
  const Diff f1 = Compare(out.fmap_left, ReadNpy(kReference + "/fmap1_realtime.npy"));
  const Diff f2 = Compare(out.fmap_right, ReadNpy(kReference + "/fmap2_realtime.npy"));
  const Diff up = Compare(out.flow, ReadNpy(kReference + "/flow_up_realtime.npy"));
  const Diff low = Compare(out.flow_lowres, ReadNpy(kReference + "/flow_lowres_realtime.npy"));
  std::printf("fmap1 max abs %.3g (rel %.3g); fmap2 max abs %.3g (rel %.3g); flow_up max abs %.3g px; "
              "flow_lowres max abs %.3g px\n",
              f1.max_abs, f1.max_rel, f2.max_abs, f2.max_rel, up.max_abs, low.max_abs);
  EXPECT_LT(f1.max_rel, 1e-4);
  EXPECT_LT(f2.max_rel, 1e-4);
  EXPECT_LT(up.max_abs, 1e-2);
  EXPECT_LT(low.max_abs, 1e-2);
}

// bfloat16 convolutions against the official float32 outputs: near them, and (the control) not
// equal to them, or the option would not have changed the arithmetic.
TEST(RaftStereo, BFloat16ConvolutionsStayNearTheOfficialFloat32Outputs) {
  REQUIRE_REFERENCE();
  const auto matcher = ReferenceMatcher(false, RaftPrecision::kBFloat16);
  EXPECT_EQ(matcher->config().precision, RaftPrecision::kBFloat16);
  const RaftOutputs out = matcher->Infer(ReadPng("left.png"), ReadPng("right.png"));
  const Diff f1 = Compare(out.fmap_left, ReadNpy(kReference + "/fmap1_realtime.npy"));
  const Diff up = Compare(out.flow, ReadNpy(kReference + "/flow_up_realtime.npy"));
  std::printf("bfloat16: fmap1 max rel %.3g; flow_up max abs %.3g px, mean abs %.3g px\n", f1.max_rel, up.max_abs,
              up.mean_abs);
  EXPECT_LT(f1.max_rel, 0.03);
  EXPECT_LT(up.max_abs, 0.3);
  EXPECT_LT(up.mean_abs, 0.05);
  EXPECT_GT(f1.max_rel, 1e-3);
  EXPECT_GT(up.max_abs, 1e-3);
}

TEST(RaftStereo, MatchReturnsMinusFlowAndTheNetworkFeatures) {
  REQUIRE_REFERENCE();
  const auto matcher = ReferenceMatcher(true);
  const cv::Mat left = ReadPng("left.png"), right = ReadPng("right.png");
  const StereoMatch match = matcher->Match(left, right);
  const RaftOutputs& out = matcher->last_outputs();
  ASSERT_EQ(match.disparity.size(), left.size());
  ASSERT_EQ(out.flow.shape, (std::vector<int64_t>{1, 1, 128, 160}));
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 160; ++x) ASSERT_EQ(match.disparity.at<float>(y, x), -out.flow.data[y * 160 + x]);
  for (const auto* pair : {&match.left_features, &match.right_features}) {
    EXPECT_EQ(pair->channels, 256);
    EXPECT_EQ(pair->stride, 8);
    EXPECT_EQ(pair->Height(), 16);
    EXPECT_EQ(pair->Width(), 20);
  }
  // No padding at 160×128: the feature map is the network's, pixel-major.
  const NpyArray& f = out.fmap_left;
  for (int c : {0, 17, 255})
    for (int i : {0, 7, 15})
      for (int j : {0, 9, 19}) EXPECT_EQ(match.left_features.Pixel(i, j)[c], f.data[(c * 16 + i) * 20 + j]);
  EXPECT_TRUE(match.disparity_right.empty());
}

TEST(RaftStereo, StereoStageRunsTheCosineConfidenceOnRaftFeatures) {
  REQUIRE_REFERENCE();
  StereoOptions options;
  options.matcher = MatcherKind::kRaft;
  options.raft.weights = kReference + "/ckpt_realtime.pth";
  options.confidence.mode = ConfidenceMode::kCosine;
  options.threads = 2;
  StereoDepth stereo(options);
  EXPECT_EQ(stereo.matcher().Name(), "raft");
  const StereoFrame frame = stereo.Compute(ReadPng("left.png"), ReadPng("right.png"), 100.0, 0.1);
  const cv::Mat expected = CosineConfidence(stereo.last_match().disparity, stereo.last_match().left_features,
                                            stereo.last_match().right_features, 1);
  int finite = 0;
  for (int y = 0; y < frame.confidence.rows; ++y)
    for (int x = 0; x < frame.confidence.cols; ++x) {
      const float c = frame.confidence.at<float>(y, x), e = expected.at<float>(y, x);
      if (std::isnan(e)) {
        EXPECT_TRUE(std::isnan(c));
        continue;
      }
      ++finite;
      EXPECT_FLOAT_EQ(c, e);
    }
  EXPECT_GT(finite, 160 * 128 / 2);
}

TEST(RaftStereo, WrongConfigurationListsMissingExtraAndMisshapedTensors) {
  REQUIRE_REFERENCE();
  RaftOptions options;
  options.weights = kReference + "/ckpt_realtime.pth";
  options.config = RaftPreset::kDefault;
  const std::string msg = ErrorOf([&] { MakeRaftMatcher(options, false, 1); });
  EXPECT_CONTAINS(msg, "ckpt_realtime.pth");
  EXPECT_CONTAINS(msg, "34 missing: ");
  EXPECT_CONTAINS(msg, "fnet.conv1.weight [64,3,7,7]");
  EXPECT_CONTAINS(msg, "6 extra: ");
  EXPECT_CONTAINS(msg, "conv2.1.weight [256,128,3,3]");
  EXPECT_CONTAINS(msg, "mis-shaped: ");
  EXPECT_CONTAINS(msg, "update_block.mask.2.weight [576,256,1,1] (expected [144,256,1,1])");

  options.config = RaftPreset::kAuto;
  options.n_gru_layers = 3;
  const std::string three = ErrorOf([&] { MakeRaftMatcher(options, false, 1); });
  EXPECT_CONTAINS(three, "2 missing: context_zqr_convs.2.weight [384,128,3,3], context_zqr_convs.2.bias [384]");
  EXPECT_CONTAINS(three, "update_block.gru16.convz.weight [128,256,3,3] (expected [128,384,3,3])");
  EXPECT_CONTAINS(three, "n_gru_layers=3");
}

TEST(RaftStereo, UnreadableCheckpointsNameTheFile) {
  REQUIRE_TORCH();
  RaftOptions options;
  EXPECT_CONTAINS(ErrorOf([&] { MakeRaftMatcher(options, false, 1); }), "no checkpoint given");
  options.weights = "/nonexistent/raft.pth";
  EXPECT_CONTAINS(ErrorOf([&] { MakeRaftMatcher(options, false, 1); }), "/nonexistent/raft.pth: cannot read");
  const std::string junk = (fs::temp_directory_path() / ("confmap_raft_junk_" + std::to_string(::getpid()) + ".pth")).string();
  std::ofstream(junk) << "this is not a zip file";
  options.weights = junk;
  const std::string msg = ErrorOf([&] { MakeRaftMatcher(options, false, 1); });
  EXPECT_CONTAINS(msg, junk + ": not a PyTorch zip checkpoint");
  fs::remove(junk);
}

RaftModelConfig TinyDefault() {
  RaftModelConfig c = RaftPresetConfig(RaftPreset::kDefault);
  c.hidden_dims = {32, 48, 32};  // smaller GRUs keep the test fast; the architecture is the default one
  return c;
}

cv::Mat Texture(int w, int h, int seed) {
  cv::Mat image(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 1.0);
  return image;
}

TEST(RaftStereo, DefaultConfigShapesForSizesNotMultipleOf32) {
  REQUIRE_TORCH();
  const RaftModelConfig config = TinyDefault();
  const auto matcher = MakeRandomRaftMatcher(config, 7, 2);
  EXPECT_EQ(matcher->config().iters, 32);
  const cv::Mat left = Texture(72, 40, 1), right = Texture(72, 40, 2);
  const RaftOutputs out = matcher->Infer(left, right);
  // 72×40 pads to 96×64: 12 columns left and right, 12 rows top and bottom.
  EXPECT_EQ(out.pad, (std::array<int, 4>{12, 12, 12, 12}));
  EXPECT_EQ(out.flow.shape, (std::vector<int64_t>{1, 1, 40, 72}));
  EXPECT_EQ(out.flow_lowres.shape, (std::vector<int64_t>{1, 2, 16, 24}));
  EXPECT_EQ(out.fmap_left.shape, (std::vector<int64_t>{1, 256, 16, 24}));
  EXPECT_EQ(out.fmap_right.shape, (std::vector<int64_t>{1, 256, 16, 24}));
  for (float v : out.flow.data) ASSERT_TRUE(std::isfinite(v));
  for (std::size_t i = 16 * 24; i < out.flow_lowres.data.size(); ++i) ASSERT_EQ(out.flow_lowres.data[i], 0.0f);

  const StereoMatch match = matcher->Match(left, right);
  EXPECT_EQ(match.disparity.size(), left.size());
  EXPECT_EQ(match.left_features.stride, 4);
  EXPECT_EQ(match.left_features.channels, 256);
  EXPECT_EQ(match.left_features.Height(), 10);
  EXPECT_EQ(match.left_features.Width(), 18);
  // The padding is a multiple of the stride here: feature (i, j) is the network's (i + 3, j + 3).
  for (int c : {0, 100, 255})
    for (int i : {0, 5, 9})
      for (int j : {0, 11, 17})
        EXPECT_EQ(match.left_features.Pixel(i, j)[c], out.fmap_left.data[(c * 16 + i + 3) * 24 + j + 3]);
}

TEST(RaftStereo, PaddingIsReplicateSplitEvenlyAsTheOfficialDemo) {
  REQUIRE_TORCH();
  RaftModelConfig config = TinyDefault();
  config.iters = 4;
  const auto matcher = MakeRandomRaftMatcher(config, 3, 2);
  const cv::Mat left = Texture(70, 41, 4), right = Texture(70, 41, 5);
  const RaftOutputs out = matcher->Infer(left, right);
  // 70 → 96: 13 left, 13 right; 41 → 64: 11 top, 12 bottom.
  ASSERT_EQ(out.pad, (std::array<int, 4>{13, 13, 11, 12}));
  cv::Mat left_p, right_p;
  cv::copyMakeBorder(left, left_p, 11, 12, 13, 13, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(right, right_p, 11, 12, 13, 13, cv::BORDER_REPLICATE);
  const RaftOutputs padded = matcher->Infer(left_p, right_p);
  EXPECT_EQ(padded.fmap_left.data, out.fmap_left.data);
  ASSERT_EQ(padded.flow.shape, (std::vector<int64_t>{1, 1, 64, 96}));
  for (int y = 0; y < 41; ++y)
    for (int x = 0; x < 70; ++x) ASSERT_EQ(out.flow.data[y * 70 + x], padded.flow.data[(y + 11) * 96 + x + 13]);

  // A shift that is no multiple of the stride: features are interpolated at the image grid.
  const StereoMatch match = matcher->Match(left, right);
  const NpyArray& f = out.fmap_left;
  auto at = [&](int c, int i, int j) { return f.data[(c * 16 + i) * 24 + j]; };
  // Feature (i, j) describes image pixel (4j, 4i) = padded (4j + 13, 4i + 11): network cell (j + 3.25, i + 2.75).
  for (int c : {0, 200})
    for (int i : {0, 4})
      for (int j : {0, 10}) {
        const float want = 0.25f * 0.75f * at(c, i + 2, j + 3) + 0.25f * 0.25f * at(c, i + 2, j + 4) +
                           0.75f * 0.75f * at(c, i + 3, j + 3) + 0.75f * 0.25f * at(c, i + 3, j + 4);
        EXPECT_NEAR(match.left_features.Pixel(i, j)[c], want, 1e-5f * (1 + std::abs(want)));
      }
}

TEST(RaftStereo, SameSeedSameOutputs) {
  REQUIRE_TORCH();
  RaftModelConfig config = TinyDefault();
  config.iters = 6;
  const cv::Mat left = Texture(64, 32, 8), right = Texture(64, 32, 9);
  const auto a = MakeRandomRaftMatcher(config, 11, 2);
  const auto b = MakeRandomRaftMatcher(config, 11, 2);
  const RaftOutputs first = a->Infer(left, right), again = a->Infer(left, right);
  EXPECT_EQ(first.flow.data, again.flow.data);
  EXPECT_EQ(first.fmap_left.data, again.fmap_left.data);
  EXPECT_EQ(b->Infer(left, right).flow.data, first.flow.data);
  const auto c = MakeRandomRaftMatcher(config, 12, 2);
  EXPECT_NE(c->Infer(left, right).flow.data, first.flow.data);
}

TEST(RaftStereo, RightDisparityFromTheMirroredPair) {
  REQUIRE_REFERENCE();
  RaftOptions options;
  options.weights = kReference + "/ckpt_realtime.pth";
  const auto matcher = MakeRaftMatcher(options, true, 2);
  const cv::Mat left = ReadPng("left.png"), right = ReadPng("right.png");
  const StereoMatch match = matcher->Match(left, right);
  ASSERT_EQ(match.disparity_right.size(), left.size());
  cv::Mat left_m, right_m;
  cv::flip(right, left_m, 1);
  cv::flip(left, right_m, 1);
  const RaftOutputs mirrored = matcher->Infer(left_m, right_m);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 160; ++x)
      ASSERT_EQ(match.disparity_right.at<float>(y, 159 - x), -mirrored.flow.data[y * 160 + x]);
}

TEST(RaftStereo, WithoutLibtorchTheMatcherSaysSo) {
  if (RaftAvailable()) GTEST_SKIP() << "this build has libtorch";
  StereoOptions options;
  options.matcher = MatcherKind::kRaft;
  options.raft.weights = "x.pth";
  EXPECT_CONTAINS(ErrorOf([&] { MakeStereoMatcher(options); }), "confmap was built without libtorch: ");
}

}  // namespace
}  // namespace confmap
