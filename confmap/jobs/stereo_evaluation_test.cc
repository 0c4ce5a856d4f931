#include "confmap/jobs/stereo_evaluation.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "tests/support/cli.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

TEST(StereoManifest, ReadsTheRealPairsWithTheirScales) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  const std::vector<std::string> names = {"mb2001_tsukuba", "mb2001_venus",     "mb2001_barn1",
                                          "mb2003_cones",   "mb2003_teddy",     "eth3d_playground",
                                          "kitti2015_000046", "mb2014q_motorcycle"};
  // The scales the folders' PROVENANCE.txt give: value / scale = disparity.
  const std::vector<double> scales = {16, 8, 8, 4, 4, 1, 256, 1};
  ASSERT_EQ(pairs.size(), names.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(pairs[i].name, names[i]);
    EXPECT_EQ(pairs[i].gt_scale, scales[i]) << names[i];
    for (const std::string* file : {&pairs[i].left, &pairs[i].right, &pairs[i].gt})
      EXPECT_TRUE(std::filesystem::is_regular_file(*file)) << *file;
  }
  EXPECT_EQ(pairs[0].gt, testing::RealDataPath("stereo/mb2001_tsukuba/truedisp.row3.col3.pgm"));
  EXPECT_EQ(pairs[0].notes, "0 = unknown");
}

// Writes `text` as <dir>/m.tsv beside three empty files a, b, g and returns the error it gives.
std::string ManifestError(const std::string& dir, const std::string& text) {
  for (const char* f : {"a.png", "b.png", "g.png"}) std::ofstream(dir + "/" + f) << "";
  const std::string path = dir + "/m.tsv";
  std::ofstream(path) << text;
  try {
    ReadStereoManifest(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(StereoManifest, BadLinesNameTheManifestAndLine) {
  const std::string dir = testing::FreshTempDir("stereo_manifest");
  const std::string m = dir + "/m.tsv";
  const std::string header = "# name\tleft\tright\tgt\tgt_scale\tnotes\n";
  const std::string good = "p\ta.png\tb.png\tg.png\t4\tfine\n";
  EXPECT_EQ(ManifestError(dir, header + good + "q a.png b.png g.png 4\n"),
            m + ":3: expected 5 or 6 tab-separated fields (name left right gt gt_scale [notes]), got 1");
  EXPECT_EQ(ManifestError(dir, header + "p\ta.png\tb.png\tg.png\tfour\n"), m + ":2: gt_scale 'four' is not a positive number");
  EXPECT_EQ(ManifestError(dir, header + "p\ta.png\tb.png\tg.png\t-1\n"), m + ":2: gt_scale '-1' is not a positive number");
  EXPECT_EQ(ManifestError(dir, header + "\n" + good + "q\ta.png\tc.png\tg.png\t1\n"),
            m + ":4: the right file " + dir + "/c.png does not exist");
  EXPECT_EQ(ManifestError(dir, header + good + good), m + ":3: the name 'p' appears twice");
  EXPECT_EQ(ManifestError(dir, header), m + ": the manifest lists no pair");
  EXPECT_EQ(ManifestError(dir, header + good), "no error");
  EXPECT_THROW(ReadStereoManifest(dir + "/none.tsv"), Error);
}

TEST(ReadStereoImage, RealMiddlebury2001PpmPairsMatchTheirGroundTruth) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  // Sizes and the RGB of tsukuba's (100, 100) decoded from the PPM bytes outside confmap.
  const cv::Mat tsukuba = ReadStereoImage(pairs[0].left);
  ASSERT_EQ(tsukuba.type(), CV_8UC3);
  ASSERT_EQ(tsukuba.size(), cv::Size(384, 288));
  EXPECT_EQ(tsukuba.at<cv::Vec3b>(100, 100), cv::Vec3b(83, 72, 85));  // BGR of RGB (85, 72, 83)
  const std::vector<cv::Size> sizes = {{384, 288}, {434, 383}, {432, 381}};
  for (int i = 0; i < 3; ++i) {
    for (const std::string* file : {&pairs[i].left, &pairs[i].right})
      EXPECT_EQ(ReadStereoImage(*file).size(), sizes[i]) << *file;
    EXPECT_EQ(ReadGroundTruthDisparity(pairs[i].gt, pairs[i].gt_scale).size(), sizes[i]) << pairs[i].gt;
  }
  EXPECT_THROW(ReadStereoImage(pairs[0].left + ".missing"), Error);
}

TEST(EvaluateStereoPair, RealTsukubaScoresAgainstItsGroundTruth) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  StereoOptions options;
  options.threads = 2;
  const StereoPairScores s = EvaluateStereoPair(pairs[0], options);
  EXPECT_EQ(s.width, 384);
  EXPECT_EQ(s.height, 288);
  EXPECT_EQ(s.metrics.gt_pixels, 87696u);  // non-zero pixels of the PGM
  EXPECT_EQ(s.num_disparities, 16);        // largest ground truth 224 / 16 = 14 px
  EXPECT_GT(s.metrics.density, 0.8);
  EXPECT_LT(s.metrics.bad2, 0.2);  // SGBM on tsukuba: a few percent wrong, as published
  EXPECT_LT(s.metrics.auc, s.metrics.auc_random);
  EXPECT_LT(s.metrics.auc_bad3, s.metrics.auc_bad3_random);
  EXPECT_GT(s.matcher_ms, 0);
  const nlohmann::json j = StereoScoresJson(s);
  EXPECT_EQ(j.at("bad3").get<double>(), s.metrics.bad3);
  EXPECT_EQ(j.at("auc_bad3_optimal").get<double>(), s.metrics.auc_bad3_optimal);

  StereoPairFiles swapped = pairs[0];
  swapped.gt = pairs[1].gt;  // venus' ground truth is 434x383
  EXPECT_THROW(EvaluateStereoPair(swapped, options), Error);
}

// The default confidence on the real suite: sparsification auc / auc_random (lower ranks errors
// better; 1 is a random ranking) averaged over the 8 pairs and on the worst pair. Control: the
// previous default, the paper's cosine times left-right consistency without disparity agreement,
// on the same matches, does clearly worse.
TEST(RealStereoSuite, DefaultConfidenceRanksErrorsOnEveryPair) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  StereoOptions combined;
  combined.threads = 2;
  StereoOptions control = combined;
  control.confidence.mode = ConfidenceMode::kCosineTimesLr;
  double mean = 0, worst = 0, control_mean = 0;
  for (const auto& pair : pairs) {
    const StereoPairScores a = EvaluateStereoPair(pair, combined), b = EvaluateStereoPair(pair, control);
    const double ratio = a.metrics.auc / a.metrics.auc_random, control_ratio = b.metrics.auc / b.metrics.auc_random;
    std::printf("%-20s combined %.3f  cosine_x_lr %.3f\n", pair.name.c_str(), ratio, control_ratio);
    EXPECT_EQ(a.metrics.bad2, b.metrics.bad2) << pair.name;  // the confidence does not change the match
    mean += ratio / pairs.size();
    control_mean += control_ratio / pairs.size();
    worst = std::max(worst, ratio);
  }
  std::printf("mean combined %.4f, cosine_x_lr %.4f; worst combined %.3f\n", mean, control_mean, worst);
  EXPECT_LE(mean, 0.22);
  EXPECT_LE(worst, 0.5);
  EXPECT_GT(control_mean, mean + 0.1);
}

// Matching from both vertical directions (sgbm.bidirectional, the default) against the top-down
// pass alone, on the same real pairs: the same pixels matched, a lower mean end-point error
// (0.596 against 0.610 px when measured) and no pair clearly worse.
TEST(RealStereoSuite, BothScanDirectionsLowerTheEndPointErrorAtTheSameDensity) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  StereoOptions both;
  both.threads = 2;
  both.sgbm.mode = SgbmMode::kThreeWay;
  both.confidence.mode = ConfidenceMode::kAgreement;  // the confidence plays no part here
  ASSERT_TRUE(both.sgbm.bidirectional);
  StereoOptions one_sided = both;
  one_sided.sgbm.bidirectional = false;
  double epe = 0, one_sided_epe = 0;
  for (const auto& pair : pairs) {
    const StereoPairScores a = EvaluateStereoPair(pair, both), b = EvaluateStereoPair(pair, one_sided);
    std::printf("%-20s epe both %.3f  one-sided %.3f\n", pair.name.c_str(), a.metrics.epe, b.metrics.epe);
    EXPECT_NEAR(a.metrics.density, b.metrics.density, 1e-9) << pair.name;
    EXPECT_LT(a.metrics.epe, b.metrics.epe + 0.01) << pair.name;
    epe += a.metrics.epe / pairs.size();
    one_sided_epe += b.metrics.epe / pairs.size();
  }
  std::printf("mean epe both %.4f, one-sided %.4f\n", epe, one_sided_epe);
  EXPECT_LT(epe, one_sided_epe - 0.008);
}

// The census mode (confmap's own SGM, both views from one volume) against OpenCV's 3-way SGBM
// run from both scan directions (the default) on the real pairs. Measured: mean end-point error
// 0.585 against 0.596 px, density 0.963 against 0.960. Its confidences rank 0.176 of random with
// the default combination and 0.161 with disparity agreement alone (SGBM's default: 0.195); the
// right view read from the same volume makes a weaker left-right check than an independent match.
TEST(RealStereoSuite, CensusModeMatchesAsWellAsSgbmWithBothViewsFromOnePass) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  StereoOptions sgbm;
  sgbm.threads = 2;
  sgbm.sgbm.mode = SgbmMode::kThreeWay;
  sgbm.confidence.mode = ConfidenceMode::kAgreement;
  StereoOptions census = sgbm;
  census.sgbm.mode = SgbmMode::kCensus;
  census.sgbm.census_smoothing = 0;  // the matcher's own precision, unblurred
  StereoOptions census_combined = census;
  census_combined.confidence.mode = ConfidenceMode::kCombined;  // the default, with the right view
  double epe = 0, density = 0, sgbm_epe = 0, sgbm_density = 0, auc = 0, combined_auc = 0;
  for (const auto& pair : pairs) {
    const StereoPairScores a = EvaluateStereoPair(pair, census), b = EvaluateStereoPair(pair, sgbm);
    const StereoPairScores c = EvaluateStereoPair(pair, census_combined);
    std::printf("%-20s census epe %.3f density %.3f auc/random %.3f (combined %.3f); sgbm epe %.3f density %.3f\n",
                pair.name.c_str(), a.metrics.epe, a.metrics.density, a.metrics.auc / a.metrics.auc_random,
                c.metrics.auc / c.metrics.auc_random, b.metrics.epe, b.metrics.density);
    EXPECT_EQ(a.metrics.bad2, c.metrics.bad2) << pair.name;  // the confidence does not change the match
    const double n = static_cast<double>(pairs.size());
    epe += a.metrics.epe / n;
    density += a.metrics.density / n;
    sgbm_epe += b.metrics.epe / n;
    sgbm_density += b.metrics.density / n;
    auc += a.metrics.auc / a.metrics.auc_random / n;
    combined_auc += c.metrics.auc / c.metrics.auc_random / n;
  }
  std::printf("census: epe %.3f density %.4f auc/random %.4f (combined %.4f); sgbm: epe %.3f density %.4f\n", epe,
              density, auc, combined_auc, sgbm_epe, sgbm_density);
  EXPECT_LT(epe, sgbm_epe + 0.005);
  EXPECT_GT(density, sgbm_density - 0.002);
  EXPECT_LT(auc, 0.175);
  EXPECT_LT(combined_auc, 0.19);
}

// A real pair as a turbid tank would show it: contrast cut to 30 % over a backscatter veil that
// brightens towards the top, and grey-level noise of σ = 2, each view its own.
StereoPairFiles Turbid(const StereoPairFiles& pair, const std::string& dir) {
  StereoPairFiles out = pair;
  cv::RNG rng(17);
  for (std::string* file : {&out.left, &out.right}) {
    cv::Mat grey = ReadStereoImage(*file), veiled(grey.size(), CV_32F);
    if (grey.channels() == 3) cv::cvtColor(grey, grey, cv::COLOR_BGR2GRAY);
    cv::Mat noise(grey.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
    for (int y = 0; y < grey.rows; ++y) {
      const float veil = 255.0f * (0.45f + 0.2f * (1.0f - static_cast<float>(y) / grey.rows));
      for (int x = 0; x < grey.cols; ++x)
        veiled.at<float>(y, x) = 0.3f * grey.at<uint8_t>(y, x) + 0.7f * veil + noise.at<float>(y, x);
    }
    cv::Mat bytes;
    veiled.convertTo(bytes, CV_8U);
    *file = dir + "/" + pair.name + (file == &out.left ? "_left.png" : "_right.png");
    cv::imwrite(*file, bytes);
  }
  return out;
}

// The census words of a noisy low-contrast view flip in flat regions and match anywhere; a light
// blur first (sgbm.census_smoothing) keeps such pairs matched. Control: the same pairs unblurred.
// Measured: density 0.855 → 0.909 and bad-3 0.191 → 0.143 on the turbid pairs; on the clear ones
// bad-3 0.0656 → 0.0662.
TEST(RealStereoSuite, CensusSmoothingKeepsTurbidPairsMatched) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const auto pairs = ReadStereoManifest(testing::RealDataPath("stereo/pairs.tsv"));
  const std::string dir = testing::FreshTempDir("turbid_pairs");
  StereoOptions smoothed;  // the realtime preset's matcher
  smoothed.threads = 2;
  ASSERT_EQ(smoothed.sgbm.mode, SgbmMode::kCensus);
  ASSERT_GT(smoothed.sgbm.census_smoothing, 0.0f);
  StereoOptions sharp = smoothed;
  sharp.sgbm.census_smoothing = 0;
  double density[2] = {0, 0}, bad3[2] = {0, 0}, clear_bad3[2] = {0, 0};
  for (const auto& pair : pairs) {
    const StereoPairFiles turbid = Turbid(pair, dir);
    const double n = static_cast<double>(pairs.size());
    for (int i = 0; i < 2; ++i) {
      const StereoOptions& o = i == 0 ? smoothed : sharp;
      const StereoMetrics t = EvaluateStereoPair(turbid, o).metrics, c = EvaluateStereoPair(pair, o).metrics;
      std::printf("%-20s %s: turbid density %.3f bad3 %.3f; clear bad3 %.4f\n", pair.name.c_str(),
                  i == 0 ? "smoothed" : "sharp   ", t.density, t.bad3, c.bad3);
      density[i] += t.density / n;
      bad3[i] += t.bad3 / n;
      clear_bad3[i] += c.bad3 / n;
    }
  }
  std::printf("turbid: density %.4f / %.4f, bad3 %.4f / %.4f; clear bad3 %.4f / %.4f (smoothed / sharp)\n", density[0],
              density[1], bad3[0], bad3[1], clear_bad3[0], clear_bad3[1]);
  EXPECT_GT(density[0], density[1] + 0.03);
  EXPECT_LT(bad3[0], bad3[1] - 0.03);
  EXPECT_LT(clear_bad3[0], clear_bad3[1] + 0.005);
}

}  // namespace
}  // namespace confmap
