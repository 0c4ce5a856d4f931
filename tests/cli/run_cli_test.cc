// End-to-end: `confmap simulate` → `confmap run` → `confmap eval-mesh`, and bad input to `run`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "confmap/io/euroc.h"
#include "confmap/io/ply.h"
#include "confmap/stereo/calibration.h"
#include "tests/support/cli.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

// A short, small tank sequence shared by the tests of this file.
const std::string& Dataset() {
  static const std::string dir = [] {
    const std::string d = testing::FreshTempDir("run_cli_dataset");
    const auto r = RunCommand(CONFMAP_CLI_PATH, "simulate --scene tank --frames 150 --width 240 --height 180 --out " + d);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return d;
  }();
  return dir;
}

TEST(RunCli, MapsASimulatedLapAndReportsAccuracy) {
  const std::string out = testing::FreshTempDir("run_cli_out");
  const auto r = RunCommand(CONFMAP_CLI_PATH, "run --dataset " + Dataset() + " --max-frames 16 --esdf --threads 2 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"mesh.ply", "surface_voxels.ply", "top.png", "side.png", "config.yaml", "metrics.json",
                        "esdf.ply", "esdf_slice.png"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  const auto m = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
  EXPECT_EQ(m.at("frames").get<int>(), 16);
  for (const char* stage : {"rectify", "stereo", "confidence", "integration", "mesh", "esdf"})
    EXPECT_TRUE(m.at("stage_ms").contains(stage)) << stage;
  EXPECT_GT(m.at("fps").get<double>(), 0.0);
  EXPECT_GT(m.at("stage_ms").at("esdf").get<double>(), 0.0);
  EXPECT_GT(m.at("esdf_voxels").get<int>(), 1000);
  // A tenth of a lap at a third of the resolution: little of the tank, but close to the truth.
  EXPECT_LT(m.at("accuracy_mean_m").get<double>(), 0.03);
  EXPECT_GT(m.at("completeness").get<double>(), 0.05);
  for (const char* key : {"map_confidence_auc", "map_confidence_auc_optimal", "map_confidence_auc_random"})
    EXPECT_TRUE(m.contains(key)) << key;
  EXPECT_LE(m.at("map_confidence_auc_optimal").get<double>(), m.at("map_confidence_auc").get<double>());
  // Without the mesh thresholds: every observed voxel, so at least as many and at least as complete.
  for (const char* key : {"map_confidence_auc_all", "map_confidence_auc_all_optimal", "map_confidence_auc_all_random",
                          "accuracy_mean_m_unthresholded", "accuracy_rmse_m_unthresholded",
                          "accuracy_p90_m_unthresholded", "completeness_unthresholded"})
    EXPECT_TRUE(m.contains(key)) << key;
  EXPECT_LE(m.at("map_confidence_auc_all_optimal").get<double>(), m.at("map_confidence_auc_all").get<double>());
  EXPECT_GE(m.at("map").at("surface_voxels_all").get<int>(), m.at("map").at("surface_voxels").get<int>());
  EXPECT_GE(m.at("completeness_unthresholded").get<double>(), m.at("completeness").get<double>());

  // eval-mesh agrees with the run's own figures.
  const auto e = RunCommand(CONFMAP_CLI_PATH, "eval-mesh --mesh " + out + "/mesh.ply --gt " + Dataset() +
                                                  "/ground_truth_mesh_visible.ply");
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const auto em = nlohmann::json::parse(e.output);
  EXPECT_NEAR(em.at("accuracy_mean_m").get<double>(), m.at("accuracy_mean_m").get<double>(), 1e-6);
  EXPECT_NEAR(em.at("completeness").get<double>(), m.at("completeness").get<double>(), 1e-4);  // float vs double tolerance

  // A run without the ESDF into the same folder leaves no ESDF files of the one before.
  const auto again = RunCommand(CONFMAP_CLI_PATH, "run --dataset " + Dataset() + " --max-frames 2 --threads 2 --out " + out);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(fs::exists(out + "/metrics.json"));
  EXPECT_FALSE(fs::exists(out + "/esdf.ply"));
  EXPECT_FALSE(fs::exists(out + "/esdf_slice.png"));
}

// The same lap mapped from an OpenCV stereo calibration and a TUM trajectory of cam0 instead of
// the sensor.yaml files and the body-frame ground truth: the simulator's cam0 is its body (T_BS =
// identity), so the map must come out the same.
TEST(RunCli, OpenCvCalibrationAndTumPosesMapLikeTheSensorFiles) {
  const std::string dir = testing::FreshTempDir("run_cli_calib");
  SaveStereoCalibration(dir + "/stereo.yaml", ReadEuroc(Dataset()).calibration);
  {
    std::ifstream in(Dataset() + "/mav0/state_groundtruth_estimate0/data.csv");
    std::ofstream out(dir + "/cam0.txt");
    out.precision(17);
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::stringstream ss(line);
      std::vector<double> v;
      for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
      out << v[0] * 1e-9 << " " << v[1] << " " << v[2] << " " << v[3] << " " << v[5] << " " << v[6] << " " << v[7]
          << " " << v[4] << "\n";  // EuRoC: t[ns] p q(w x y z); TUM: t[s] p q(x y z w)
    }
  }
  const std::string a = dir + "/sensor", b = dir + "/opencv";
  const std::string common = "run --dataset " + Dataset() + " --max-frames 6 --threads 2 --out ";
  const auto ra = RunCommand(CONFMAP_CLI_PATH, common + a);
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  const auto rb = RunCommand(CONFMAP_CLI_PATH, common + b + " --calib " + dir + "/stereo.yaml --poses " + dir + "/cam0.txt");
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  const auto ma = nlohmann::json::parse(testing::ReadFile(a + "/metrics.json"));
  const auto mb = nlohmann::json::parse(testing::ReadFile(b + "/metrics.json"));
  EXPECT_EQ(ma.at("map").at("surface_voxels"), mb.at("map").at("surface_voxels"));
  EXPECT_NEAR(ma.at("accuracy_mean_m").get<double>(), mb.at("accuracy_mean_m").get<double>(), 1e-4);
  EXPECT_NE(testing::ReadFile(b + "/config.yaml").find("stereo.yaml"), std::string::npos);  // echoed
}

// A cap below the lap's map: blocks far behind the camera go to a spill file and come back when
// the lap returns, and the outputs are those of the uncapped run, byte for byte.
TEST(RunCli, AMemoryCapSpillsBlocksAndMapsTheSameLap) {
  const std::string plain = testing::FreshTempDir("run_cli_uncapped"), capped = testing::FreshTempDir("run_cli_capped");
  const std::string args = "run --dataset " + Dataset() + " --frame-step 3 --threads 2 --out ";
  ASSERT_EQ(RunCommand(CONFMAP_CLI_PATH, args + plain).exit_code, 0);
  const auto r = RunCommand(CONFMAP_CLI_PATH, args + capped + " --max-memory-mb 20");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto a = nlohmann::json::parse(testing::ReadFile(plain + "/metrics.json"));
  const auto b = nlohmann::json::parse(testing::ReadFile(capped + "/metrics.json"));
  EXPECT_FALSE(a["memory"]["eviction"].get<bool>());
  EXPECT_EQ(a["memory"]["blocks_evicted"].get<int>(), 0);
  ASSERT_TRUE(b["memory"]["eviction"].get<bool>());
  EXPECT_GT(b["memory"]["blocks_evicted"].get<int>(), 50);
  EXPECT_GT(b["memory"]["blocks_restored"].get<int>(), 0);
  EXPECT_LT(b["memory"]["peak_voxels_mb"].get<double>(), 0.7 * a["memory"]["peak_voxels_mb"].get<double>());
  EXPECT_EQ(testing::ReadFile(plain + "/mesh.ply"), testing::ReadFile(capped + "/mesh.ply"));
  EXPECT_EQ(testing::ReadFile(plain + "/surface_voxels.ply"), testing::ReadFile(capped + "/surface_voxels.ply"));
  EXPECT_EQ(a["map"]["blocks"], b["map"]["blocks"]);
  for (const auto& entry : fs::directory_iterator(capped))  // the spill file went with the run
    EXPECT_EQ(entry.path().filename().string().find("map.spill"), std::string::npos) << entry.path();
}

void ExpectRunError(const std::string& args, const std::string& expected) {
  const std::string out = testing::FreshTempDir("run_cli_bad") + "/out";
  const auto r = RunCommand(CONFMAP_CLI_PATH, "run " + args + " --out " + out);
  EXPECT_NE(r.exit_code, 0) << r.output;
  const auto at = r.output.find("confmap: error: ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_NE(r.output.find(expected, at), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n', at), r.output.size() - 1) << r.output;
  EXPECT_FALSE(fs::exists(out + "/metrics.json"));
  EXPECT_FALSE(fs::exists(out + "/mesh.ply"));
}

// A preset comes first: the config file's keys and then the command line override it, and the
// echoed config.yaml names it and holds the values it set.
TEST(RunCli, APresetIsAppliedBeforeTheConfigFileAndTheCommandLine) {
  const auto realtime = RunCommand(CONFMAP_CLI_PATH, "defaults run");
  ASSERT_EQ(realtime.exit_code, 0) << realtime.output;
  const YAML::Node r = YAML::Load(realtime.output);
  EXPECT_EQ(r["preset"].as<std::string>(), "realtime");
  EXPECT_EQ(r["mapper"]["stereo"]["sgbm"]["mode"].as<std::string>(), "census");
  const YAML::Node q = YAML::Load(RunCommand(CONFMAP_CLI_PATH, "defaults run --preset quality").output);
  EXPECT_EQ(q["preset"].as<std::string>(), "quality");
  EXPECT_EQ(q["mapper"]["stereo"]["sgbm"]["mode"].as<std::string>(), "3way");
  EXPECT_GT(q["mapper"]["stereo"]["confidence"]["cosine_exponent"].as<double>(), 0.0);

  const std::string dir = testing::FreshTempDir("run_cli_preset");
  std::ofstream(dir + "/cfg.yaml") << "preset: quality\nmapper:\n  stereo:\n    sgbm:\n      num_disparities: 64\n";
  auto echoed = [&](const std::string& flags) {
    const std::string out = dir + "/out";
    const auto run = RunCommand(CONFMAP_CLI_PATH, "run --dataset " + Dataset() + " --max-frames 2 --threads 2 --config " +
                                                      dir + "/cfg.yaml " + flags + " --out " + out);
    EXPECT_EQ(run.exit_code, 0) << run.output;
    return YAML::LoadFile(out + "/config.yaml");
  };
  const YAML::Node file = echoed("");
  EXPECT_EQ(file["preset"].as<std::string>(), "quality");
  EXPECT_EQ(file["mapper"]["stereo"]["sgbm"]["mode"].as<std::string>(), "3way");    // from the preset
  EXPECT_EQ(file["mapper"]["stereo"]["sgbm"]["num_disparities"].as<int>(), 64);   // the file over it
  const YAML::Node flag = echoed("--preset realtime --confidence agreement");
  EXPECT_EQ(flag["preset"].as<std::string>(), "realtime");                         // --preset over the file's
  EXPECT_EQ(flag["mapper"]["stereo"]["sgbm"]["mode"].as<std::string>(), "census");
  EXPECT_EQ(flag["mapper"]["stereo"]["sgbm"]["num_disparities"].as<int>(), 64);
  EXPECT_EQ(flag["mapper"]["stereo"]["confidence"]["mode"].as<std::string>(), "agreement");  // the flag over both
  // The echo reads back as the same options.
  std::ofstream(dir + "/cfg.yaml") << testing::ReadFile(dir + "/out/config.yaml");
  const YAML::Node again = echoed("");
  EXPECT_EQ(YAML::Dump(again), YAML::Dump(flag));
}

TEST(RunCli, BadInputNamesTheFileAndLeavesNoFinishedFolder) {
  const std::string copy = testing::FreshTempDir("run_cli_copy");
  fs::copy(Dataset(), copy, fs::copy_options::recursive);
  ExpectRunError("--dataset /nonexistent", "/nonexistent: not a folder");

  // A config key that does not exist, and one of the wrong type.
  std::ofstream(copy + "/bad.yaml") << "mapper:\n  tsdf:\n    voxel_sise: 0.1\n";
  ExpectRunError("--dataset " + copy + " --config " + copy + "/bad.yaml", "bad.yaml.mapper.tsdf: unknown option 'voxel_sise'");
  ExpectRunError("--dataset " + copy + " --config " + copy, "cannot open the config file (it is a folder)");
  std::ofstream(copy + "/keys.yaml") << "? [a]\n: 1\n";
  ExpectRunError("--dataset " + copy + " --config " + copy + "/keys.yaml", "keys.yaml: line 1: an option name must be");
  std::ofstream(copy + "/bad2.yaml") << "max_frames: many\n";
  ExpectRunError("--dataset " + copy + " --config " + copy + "/bad2.yaml", "bad2.yaml.max_frames: expected an integer");

  // A calibration that does not exist, one that is not a stereo rig, and one with no camera-to-IMU
  // transform while the poses are the body-frame ground truth.
  ExpectRunError("--dataset " + copy + " --calib " + copy + "/none.yaml", "none.yaml: cannot open the calibration file");
  std::ofstream(copy + "/mono.yaml") << "cam0:\n  camera_model: pinhole\n  intrinsics: [360, 360, 120, 90]\n"
                                        "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n"
                                        "  resolution: [240, 180]\n";
  ExpectRunError("--dataset " + copy + " --calib " + copy + "/mono.yaml", "mono.yaml: cam1: missing");
  std::ofstream(copy + "/opencv.yaml")
      << "%YAML:1.0\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 360., 0., 120., 0., 360., 90., 0., 0., 1. ]\n"
         "D1: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n"
         "K2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 360., 0., 120., 0., 360., 90., 0., 0., 1. ]\n"
         "D2: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n"
         "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
         "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.1, 0., 0. ]\n";
  ExpectRunError("--dataset " + copy + " --calib " + copy + "/opencv.yaml", "opencv.yaml: gives no camera-to-IMU transform");

  // Voxels too small for the extent: refused from the estimate before the first frame, not by
  // bad_alloc a minute in; and a cap of the user's own below the estimate of normal voxels.
  ExpectRunError("--dataset " + copy + " --voxel-size 0.002", "MiB of map, more than the ");
  ExpectRunError("--dataset " + copy + " --max-memory-mb 0.5", "more than the cap of 0.5 MiB (mapper.max_memory_mb / --max-memory-mb)");
  // Options whose limits depend on others, checked before the first frame too.
  ExpectRunError("--dataset " + copy + " --z-max -1", "stereo.depth: expected 0 ≤ z_min < z_max (--z-max)");
  ExpectRunError("--dataset " + copy + " --esdf --esdf-max-distance 100", "mapper.esdf.max_distance: at most 127 voxels");
  ExpectRunError("--dataset " + copy + " --max-memory-mb -3", "must be 0 (the memory available) or a positive number of MiB");

  // A trajectory that does not cover the frames.
  std::ofstream(copy + "/short.txt") << "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 0 1\n";
  ExpectRunError("--dataset " + copy + " --poses " + copy + "/short.txt", "short.txt: trajectory covers");

  // Right frames that do not pair with the left ones.
  {
    std::ifstream in(copy + "/mav0/cam1/data.csv");
    std::string header, line, rest;
    std::getline(in, header);
    std::getline(in, line);
    for (std::string l; std::getline(in, l);) rest += l + "\n";
    std::ofstream(copy + "/mav0/cam1/data.csv") << header << "\n" << "5" << line << "\n" << rest;
  }
  ExpectRunError("--dataset " + copy, "have no right frame within 1 ms");

  // A missing camera.
  fs::remove_all(copy + "/mav0/cam1");
  ExpectRunError("--dataset " + copy, "missing camera folder cam1");
}

// A data set and an output folder whose names are not valid UTF-8 (another encoding's) map to the
// end: the JSON outputs carry U+FFFD in place of the bad byte instead of failing the last write
// (once, "invalid UTF-8 byte at index 5" naming no file, and no metrics.json).
TEST(RunCli, FolderNamesThatAreNotUtf8AreWrittenWithAReplacementCharacter) {
  const std::string dir = testing::FreshTempDir("not_utf8");
  const std::string data = dir + "/ds\xff", out = dir + "/out\xfe";
  fs::create_directory_symlink(Dataset(), data);
  const auto r = RunCommand(CONFMAP_CLI_PATH, "run --dataset '" + data + "' --max-frames 4 --threads 2 --out '" + out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto metrics = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));  // valid UTF-8, or it throws
  EXPECT_NE(metrics["ground_truth_mesh"].get<std::string>().find("ds\xEF\xBF\xBD/"), std::string::npos)
      << metrics["ground_truth_mesh"];
  EXPECT_TRUE(fs::is_regular_file(out + "/config.yaml"));
}

// `explore --seed S` seeds the world and the planner's samples alike (the planner kept its default
// of 1 once: the flag's callback read the simulator's field before CLI11 had set it); a seed past
// 2^63 - 1 or an endless budget is refused in one line, before anything is rendered.
TEST(ExploreCli, TheSeedReachesThePlannerAndAbsurdDivesAreRefused) {
  const std::string out = testing::FreshTempDir("explore_seed");
  const std::string small = " --scene tank --budget-m 0.5 --width 160 --height 120";
  const auto r = RunCommand(CONFMAP_CLI_PATH, "explore" + small + " --seed 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node config = YAML::LoadFile(out + "/config.yaml");
  EXPECT_EQ(config["planner"]["seed"].as<uint64_t>(), 3u);
  EXPECT_EQ(config["simulator"]["seed"].as<int64_t>(), 3);
  const auto metrics = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
  EXPECT_EQ(metrics["explore"]["seed"], 3);
  EXPECT_TRUE(fs::is_regular_file(out + "/plan.json"));
  for (const auto& [args, message] :
       {std::pair{std::string(" --budget-m inf"), std::string("budget_m (--budget-m): must be more than 0 and at most 5000 m, got inf")},
        std::pair{std::string(" --budget-m 1e9"), std::string("budget_m (--budget-m): must be more than 0 and at most 5000 m")},
        std::pair{std::string(" --seed 9223372036854775808"),
                  std::string("--seed: must be a whole number from 0 to 9223372036854775807, got '9223372036854775808'")},
        std::pair{std::string(" --seed -1"), std::string("--seed: must be a whole number")}}) {
    const std::string bad = testing::FreshTempDir("explore_bad");
    const auto refused = RunCommand(CONFMAP_CLI_PATH, "explore --scene tank --out " + bad + args);
    EXPECT_NE(refused.exit_code, 0) << args;
    EXPECT_NE(refused.output.find("confmap: error: " + message), std::string::npos) << refused.output;
    EXPECT_FALSE(fs::exists(bad + "/metrics.json")) << args;
  }
}

// A dive killed over a finished one leaves no metrics.json, plan.json or explore.png of the old
// dive beside the new one's files: explore claims and clears the folder before its first file
// and writes metrics.json once, last.
TEST(ExploreCli, ADiveKilledOverAFinishedOneLeavesNoOldResults) {
  const std::string out = testing::FreshTempDir("explore_killed");
  for (const char* file : {"metrics.json", "plan.json", "explore.png"}) std::ofstream(out + "/" + file) << "old dive\n";
  const auto killed = RunCommand("/usr/bin/timeout", std::string("-s KILL 4 '") + CONFMAP_CLI_PATH +
                                                         "' explore --scene tank --budget-m 40 --width 160 --height 120"
                                                         " --out " + out);
  ASSERT_NE(killed.exit_code, 0) << "the dive finished inside 4 s; give it a longer budget\n" << killed.output;
  for (const char* file : {"metrics.json", "plan.json", "explore.png"}) EXPECT_FALSE(fs::exists(out + "/" + file)) << file;
}

}  // namespace
}  // namespace confmap
