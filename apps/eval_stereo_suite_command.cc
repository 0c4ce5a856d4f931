// `confmap eval-stereo-suite`: eval-stereo over every pair of a manifest, printed as a table with
// the mean row and written as JSON with the same figures.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "apps/stereo_eval_options.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/atomic_file.h"
#include "confmap/jobs/stereo_evaluation.h"

namespace confmap::cli {
namespace {

struct SuiteArgs {
  std::string manifest, json;
  StereoEvalOptions stereo;
};

double Ratio(double a, double b) { return b > 0 ? a / b : std::nan(""); }

// One table row from a pair's JSON (or the mean's), numbers missing from it printed as "-".
void PrintRow(std::FILE* out, const std::string& name, const std::string& size, const nlohmann::json& j) {
  const auto number = [&](const char* key, int decimals, int width) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return fmt::format("{:>{}}", "-", width);
    return fmt::format("{:>{}.{}f}", it->get<double>(), width, decimals);
  };
  std::fprintf(out, "%-20s %9s %s %s %s %s %s %s %s %s %s\n", name.c_str(), size.c_str(), number("epe", 3, 6).c_str(),
               number("bad2", 4, 6).c_str(), number("bad3", 4, 6).c_str(), number("density", 4, 7).c_str(),
               number("auc_ratio", 4, 14).c_str(), number("auc_bad3", 4, 8).c_str(),
               number("auc_bad3_optimal", 4, 16).c_str(), number("matcher_ms", 1, 10).c_str(),
               number("confidence_ms", 1, 13).c_str());
  std::fflush(out);
}

void Run(SuiteArgs& a) {
  const StereoOptions& options = a.stereo.Resolve();
  const auto pairs = ReadStereoManifest(a.manifest);
  if (!a.json.empty() && a.json != "-") {
    const auto folder = std::filesystem::path(a.json).parent_path();
    if (!folder.empty() && !std::filesystem::is_directory(folder))
      Fail("{}: cannot write the JSON there (no folder {})", a.json, folder.string());
  }
  // With the JSON on stdout the table goes to stderr, so stdout stays one JSON document.
  std::FILE* table = a.json == "-" ? stderr : stdout;
  std::fprintf(table, "%-20s %9s %6s %6s %6s %7s %14s %8s %16s %10s %13s\n", "name", "size", "epe", "bad2", "bad3",
               "density", "auc/auc_random", "auc_bad3", "auc_bad3_optimal", "matcher_ms", "confidence_ms");
  std::fflush(table);
  nlohmann::json rows = nlohmann::json::array();
  std::map<std::string, std::pair<double, int>> sums;  // key → (sum, pairs with a number)
  for (const StereoPairFiles& pair : pairs) {
    const StereoPairScores s = EvaluateStereoPair(pair, options, a.stereo.num_disparities);
    nlohmann::json row = StereoScoresJson(s);
    row["auc_ratio"] = Ratio(s.metrics.auc, s.metrics.auc_random);
    for (const auto& [key, value] : row.items())
      if (value.is_number_float() && std::isfinite(value.get<double>())) {
        sums[key].first += value.get<double>();
        ++sums[key].second;
      }
    row["name"] = pair.name;
    row["width"] = s.width;
    row["height"] = s.height;
    row["notes"] = pair.notes;
    PrintRow(table, pair.name, fmt::format("{}x{}", s.width, s.height), row);
    rows.push_back(std::move(row));
  }
  nlohmann::json mean = nlohmann::json::object();
  for (const auto& [key, sum] : sums) mean[key] = sum.first / sum.second;
  PrintRow(table, "mean", "-", mean);

  if (a.json.empty()) return;
  const nlohmann::json out = {
      {"manifest", a.manifest},
      {"preset", EnumToString(a.stereo.preset)},
      {"matcher", EnumToString(options.matcher)},
      {"sgbm_mode", EnumToString(options.sgbm.mode)},
      {"confidence", EnumToString(options.confidence.mode)},
      {"features", EnumToString(options.features.kind)},
      {"pairs", rows},
      {"mean", mean},
  };
  if (a.json == "-") {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    WriteTextFileAtomically(a.json, JsonFileText(out));
  }
}

std::function<void()> Setup(CLI::App& app) {
  auto a = std::make_shared<SuiteArgs>();
  app.add_option("--manifest", a->manifest,
                 "Tab-separated pairs, one a line: name, left, right, gt, gt_scale, notes (paths relative to the "
                 "manifest's folder; '#' lines skipped)")
      ->required();
  app.add_option("--json", a->json,
                 "Also write the table as JSON to this file (atomically), or to stdout with '-' (the table then goes "
                 "to stderr)");
  AddStereoEvalOptions(app, a->stereo);
  return [a] { Run(*a); };
}

}  // namespace
}  // namespace confmap::cli

CONFMAP_REGISTER_COMMAND(eval_stereo_suite, "eval-stereo-suite",
                         "Score stereo and confidence on every pair of a manifest: table, mean and JSON",
                         confmap::cli::Setup);
