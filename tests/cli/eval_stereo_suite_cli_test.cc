// End-to-end: `confmap eval-stereo-suite` on the real stereo pairs, and bad manifests.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/stereo/confidence.h"
#include "tests/support/cli.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string f; in >> f;) fields.push_back(f);
  return fields;
}

// The default (realtime) preset on the real pairs against the quality preset: its confidence ranks
// errors at most 0.20 of random on average and no pair's above 0.5, and no pair's bad-3 is worse
// than the quality preset's by more than 0.02.
TEST(EvalStereoSuiteCli, RealPairsHoldTheRealtimePresetToTheQualityPresetsBad3) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  auto suite = [](const std::string& flags) {
    const auto r = RunCommand(CONFMAP_CLI_PATH, "eval-stereo-suite --manifest " +
                                                    testing::RealDataPath("stereo/pairs.tsv") + " --threads 2 --json - " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    // The table goes to stderr with --json -, so the JSON document is what follows the table.
    const auto start = r.output.find("{\n");
    return nlohmann::json::parse(r.output.substr(start == std::string::npos ? 0 : start));
  };
  const nlohmann::json realtime = suite(""), quality = suite("--preset quality");
  EXPECT_EQ(realtime.at("preset"), "realtime");
  EXPECT_EQ(realtime.at("sgbm_mode"), "census");
  EXPECT_EQ(quality.at("preset"), "quality");
  EXPECT_EQ(quality.at("sgbm_mode"), "3way");
  ASSERT_EQ(realtime.at("pairs").size(), quality.at("pairs").size());
  EXPECT_LE(realtime.at("mean").at("auc_ratio").get<double>(), 0.20);
  for (std::size_t i = 0; i < realtime.at("pairs").size(); ++i) {
    const auto& r = realtime.at("pairs")[i];
    const auto& q = quality.at("pairs")[i];
    SCOPED_TRACE(r.at("name").get<std::string>());
    EXPECT_LE(r.at("auc_ratio").get<double>(), 0.5);
    EXPECT_LE(r.at("bad3").get<double>(), q.at("bad3").get<double>() + 0.02);
  }
}

TEST(EvalStereoSuiteCli, RealManifestGivesATableOfEightPairsAndTheMeanAsJson) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/pairs.tsv");
  const std::string out = testing::FreshTempDir("suite_cli");
  const std::string json_path = out + "/suite.json";
  const auto r = RunCommand(CONFMAP_CLI_PATH, "eval-stereo-suite --manifest " + testing::RealDataPath("stereo/pairs.tsv") +
                                                  " --threads 2 --json " + json_path);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The pairs and their sizes as the files' headers give them.
  const std::vector<std::string> names = {"mb2001_tsukuba", "mb2001_venus",     "mb2001_barn1",
                                          "mb2003_cones",   "mb2003_teddy",     "eth3d_playground",
                                          "kitti2015_000046", "mb2014q_motorcycle"};
  const std::vector<std::string> sizes = {"384x288", "434x383", "432x381", "450x375",
                                          "450x375", "941x490", "1242x375", "741x497"};
  const auto lines = Lines(r.output);
  ASSERT_EQ(lines.size(), 1 + names.size() + 1) << r.output;
  EXPECT_EQ(Fields(lines[0]),
            (std::vector<std::string>{"name", "size", "epe", "bad2", "bad3", "density", "auc/auc_random", "auc_bad3",
                                      "auc_bad3_optimal", "matcher_ms", "confidence_ms"}));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto f = Fields(lines[1 + i]);
    ASSERT_EQ(f.size(), 11u) << lines[1 + i];
    EXPECT_EQ(f[0], names[i]);
    EXPECT_EQ(f[1], sizes[i]);
  }
  EXPECT_EQ(Fields(lines.back()).front(), "mean");

  const auto j = nlohmann::json::parse(testing::ReadFile(json_path));
  ASSERT_EQ(j.at("pairs").size(), names.size());
  const std::vector<std::string> keys = {"epe",          "bad2",      "bad3",     "density",          "auc",
                                         "auc_optimal",  "auc_random", "auc_ratio", "auc_bad3",        "auc_bad3_optimal",
                                         "auc_bad3_random", "bad3_est", "matcher_ms", "confidence_ms"};
  double epe_sum = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& p = j.at("pairs")[i];
    EXPECT_EQ(p.at("name").get<std::string>(), names[i]);
    EXPECT_EQ(std::to_string(p.at("width").get<int>()) + "x" + std::to_string(p.at("height").get<int>()), sizes[i]);
    for (const auto& key : keys) EXPECT_TRUE(p.contains(key)) << names[i] << " " << key;
    // The table prints the JSON's figures.
    EXPECT_NEAR(std::stod(Fields(lines[1 + i])[2]), p.at("epe").get<double>(), 5e-4) << names[i];
    // The literature's optimum and random, from the pair's own bad-3 rate.
    const double b3 = p.at("bad3_est").get<double>();
    EXPECT_NEAR(p.at("auc_bad3_optimal").get<double>(), b3 + (1 - b3) * std::log(1 - b3), 1e-9) << names[i];
    EXPECT_NEAR(p.at("auc_bad3_random").get<double>(), b3, 1e-12) << names[i];
    EXPECT_GT(p.at("auc_bad3").get<double>(), p.at("auc_bad3_optimal").get<double>()) << names[i];
    EXPECT_NEAR(p.at("auc_ratio").get<double>(), p.at("auc").get<double>() / p.at("auc_random").get<double>(), 1e-12);
    EXPECT_LE(p.at("bad3").get<double>(), p.at("bad2").get<double>()) << names[i];
    EXPECT_GT(p.at("density").get<double>(), 0.5) << names[i];
    epe_sum += p.at("epe").get<double>();
  }
  for (const auto& key : keys) EXPECT_TRUE(j.at("mean").contains(key)) << key;
  EXPECT_NEAR(j.at("mean").at("epe").get<double>(), epe_sum / names.size(), 1e-12);
  EXPECT_EQ(j.at("confidence").get<std::string>(), EnumToString(ConfidenceOptions().mode));  // the default, echoed
}

TEST(EvalStereoSuiteCli, RealManifestJsonToStdoutIsOneDocumentAndTheTableGoesToStderr) {
  CONFMAP_REQUIRE_REAL_DATA("stereo/mb2001_tsukuba/truedisp.row3.col3.pgm");
  const std::string dir = testing::FreshTempDir("suite_cli_stdout");
  const std::string tsukuba = testing::RealDataPath("stereo/mb2001_tsukuba/");
  std::ofstream(dir + "/one.tsv") << "# name\tleft\tright\tgt\tgt_scale\tnotes\n"
                                  << "tsukuba\t" << tsukuba << "scene1.row3.col3.ppm\t" << tsukuba
                                  << "scene1.row3.col4.ppm\t" << tsukuba << "truedisp.row3.col3.pgm\t16\n";
  const std::string table = dir + "/table.txt";
  // Through a pipe, so that only stdout reaches the output.
  const auto r = RunCommand(CONFMAP_CLI_PATH, "eval-stereo-suite --manifest " + dir +
                                                  "/one.tsv --confidence cosine --threads 2 --json - 2>" + table +
                                                  " | cat");
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j.at("pairs").size(), 1u);
  EXPECT_EQ(j.at("pairs")[0].at("name").get<std::string>(), "tsukuba");
  EXPECT_EQ(j.at("confidence").get<std::string>(), "cosine");
  const auto lines = Lines(testing::ReadFile(table));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(Fields(lines[1]).front(), "tsukuba");
}

void ExpectSuiteError(const std::string& args, const std::string& expected, const std::string& json_path) {
  const auto r = RunCommand(CONFMAP_CLI_PATH, "eval-stereo-suite " + args + " --json " + json_path);
  EXPECT_NE(r.exit_code, 0) << r.output;
  const auto at = r.output.find("confmap: error: ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_EQ(r.output.substr(at), "confmap: error: " + expected + "\n") << r.output;
  EXPECT_FALSE(fs::exists(json_path));
}

TEST(EvalStereoSuiteCli, BadManifestNamesTheManifestAndLine) {
  const std::string dir = testing::FreshTempDir("suite_cli_bad");
  for (const char* f : {"l.png", "r.png", "g.png"}) std::ofstream(dir + "/" + f) << "";
  const std::string header = "# name\tleft\tright\tgt\tgt_scale\tnotes\n";
  std::ofstream(dir + "/scale.tsv") << header << "a\tl.png\tr.png\tg.png\t4\n"
                                    << "b\tl.png\tr.png\tg.png\tx\tnotes\n";
  ExpectSuiteError("--manifest " + dir + "/scale.tsv", dir + "/scale.tsv:3: gt_scale 'x' is not a positive number",
                   dir + "/out.json");
  std::ofstream(dir + "/fields.tsv") << header << "a l.png r.png g.png 4\n";
  ExpectSuiteError("--manifest " + dir + "/fields.tsv",
                   dir + "/fields.tsv:2: expected 5 or 6 tab-separated fields (name left right gt gt_scale [notes]), got 1",
                   dir + "/out.json");
  std::ofstream(dir + "/missing.tsv") << header << "a\tl.png\tnone.png\tg.png\t4\n";
  ExpectSuiteError("--manifest " + dir + "/missing.tsv",
                   dir + "/missing.tsv:2: the right file " + dir + "/none.png does not exist", dir + "/out.json");
  ExpectSuiteError("--manifest " + dir + "/absent.tsv", dir + "/absent.tsv: cannot read the manifest",
                   dir + "/out.json");
  // Files that exist but are no images: the error names the file, and no JSON is left.
  std::ofstream(dir + "/junk.tsv") << header << "a\tl.png\tr.png\tg.png\t4\n";
  ExpectSuiteError("--manifest " + dir + "/junk.tsv", dir + "/l.png: cannot read the image", dir + "/out.json");
  ExpectSuiteError("--manifest " + dir + "/junk.tsv", dir + "/no/out.json: cannot write the JSON there (no folder " +
                   dir + "/no)", dir + "/no/out.json");
}

TEST(EvalStereoSuiteCli, HelpDocumentsEveryOption) {
  const auto r = RunCommand(CONFMAP_CLI_PATH, "eval-stereo-suite --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* flag : {"--manifest", "--json", "--config", "--matcher", "--confidence", "--features", "--window",
                           "--dilation", "--stride", "--num-disparities", "--sgbm-mode", "--pad-left", "--threads"})
    EXPECT_NE(r.output.find(flag), std::string::npos) << flag;
}

}  // namespace
}  // namespace confmap
