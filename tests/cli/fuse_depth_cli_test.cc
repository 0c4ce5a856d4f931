// End-to-end: `confmap fuse-depth` on a TUM RGB-D sequence rendered from an analytic room.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "confmap/io/ply.h"
#include "confmap/io/tum.h"
#include "tests/support/cli.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

const sim::Scene& Room() {
  static const sim::Scene scene =
      testing::RoomScene(Eigen::Vector3d(-2, -2, 0), Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(0.5, 0.3, 0.6), 0.4);
  return scene;
}

// Writes a TUM RGB-D folder: 16-bit depth ×5000, grey images, ground truth.
std::string WriteSequence(const std::string& name) {
  const std::string dir = testing::FreshTempDir(name);
  fs::create_directories(dir + "/depth");
  fs::create_directories(dir + "/rgb");
  const PinholeCamera cam = testing::SmallCamera(128, 96);
  std::ofstream depth_txt(dir + "/depth.txt"), rgb_txt(dir + "/rgb.txt");
  depth_txt << "# depth maps\n";
  std::vector<StampedPose> poses;
  const auto orbit = testing::OrbitPoses(Eigen::Vector3d(0, 0, 0.6), 1.3, 0.6, 12);
  for (std::size_t i = 0; i < orbit.size(); ++i) {
    const double t = 100.0 + 0.1 * i;
    const cv::Mat depth = sim::RenderDepth(Room(), cam, orbit[i]);
    cv::Mat raw;
    depth.convertTo(raw, CV_16U, 5000.0);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.6f", t);
    cv::imwrite(dir + "/depth/" + stamp + ".png", raw);
    cv::imwrite(dir + "/rgb/" + stamp + ".png", cv::Mat(cam.height, cam.width, CV_8U, cv::Scalar(90 + 10 * (i % 5))));
    depth_txt << stamp << " depth/" << stamp << ".png\n";
    rgb_txt << stamp << " rgb/" << stamp << ".png\n";
    poses.push_back({t + 0.005, orbit[i]});
  }
  WriteTumTrajectory(dir + "/groundtruth.txt", poses);
  return dir;
}

std::string Intrinsics() {
  const PinholeCamera cam = testing::SmallCamera(128, 96);
  std::ostringstream s;
  s << std::setprecision(10) << "--fx " << cam.fx << " --fy " << cam.fy << " --cx " << cam.cx << " --cy " << cam.cy;
  return s.str();
}

TEST(FuseDepthCli, WritesAccurateMeshVoxelsConfigAndTiming) {
  const std::string seq = WriteSequence("cli_seq");
  const std::string out = testing::FreshTempDir("cli_out") + "/result";
  const auto r = RunCommand(CONFMAP_CLI_PATH, "fuse-depth --tum " + seq + " " + Intrinsics() +
                                                  " --voxel-size 0.04 --truncation 0.16 --threads 2 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12/12 frames"), std::string::npos) << r.output;

  const Mesh mesh = ReadPlyMesh(out + "/mesh.ply");
  ASSERT_GT(mesh.triangles.size(), 1000u);
  double sum = 0;
  for (const auto& v : mesh.vertices) sum += std::abs(Room().SignedDistance(v.cast<double>()));
  EXPECT_LT(sum / mesh.vertices.size(), 0.1 * 0.04);
  EXPECT_GT(ReadPlyMesh(out + "/surface_voxels.ply").vertices.size(), 500u);

  const auto timing = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
  EXPECT_EQ(timing.at("frames").get<int>(), 12);
  for (const char* key : {"fps", "stage_ms", "map", "peak_rss_mb", "depth_input"}) EXPECT_TRUE(timing.contains(key)) << key;
  EXPECT_GT(timing.at("map").at("blocks").get<int>(), 0);
  EXPECT_GT(timing.at("stage_ms").at("integration").get<double>(), 0.0);
  EXPECT_EQ(timing.at("depth_input").at("pixels").get<int>(), 12 * 128 * 96);

  // The echoed config reproduces the run.
  const std::string config = testing::ReadFile(out + "/config.yaml");
  EXPECT_NE(config.find("voxel_size: 0.04"), std::string::npos) << config;
  const std::string out2 = testing::FreshTempDir("cli_out2");
  const auto again = RunCommand(CONFMAP_CLI_PATH, "fuse-depth --config " + out + "/config.yaml --out " + out2);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(testing::ReadFile(out2 + "/mesh.ply"), testing::ReadFile(out + "/mesh.ply"));
}

// Points and their `distance` of a binary PLY with float properties x y z distance, in that order.
std::vector<std::array<float, 4>> ReadEsdfPly(const std::string& path) {
  const std::string bytes = testing::ReadFile(path);
  const std::size_t body = bytes.find("end_header\n");
  EXPECT_NE(bytes.find("property float distance"), std::string::npos);
  EXPECT_NE(body, std::string::npos);
  std::vector<std::array<float, 4>> out((bytes.size() - body - 11) / 16);
  std::memcpy(out.data(), bytes.data() + body + 11, out.size() * 16);
  return out;
}

TEST(FuseDepthCli, EsdfWritesDistancesSliceAndTiming) {
  const std::string seq = WriteSequence("cli_esdf_seq");
  const std::string out = testing::FreshTempDir("cli_esdf_out");
  const auto r = RunCommand(CONFMAP_CLI_PATH, "fuse-depth --tum " + seq + " " + Intrinsics() +
                                                  " --voxel-size 0.04 --truncation 0.16 --threads 2 --esdf"
                                                  " --esdf-max-distance 1.0 --esdf-variant site --esdf-slice-height 0.6"
                                                  " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto points = ReadEsdfPly(out + "/esdf.ply");
  ASSERT_GT(points.size(), 20000u);
  double sum = 0;
  for (const auto& p : points) {
    const double truth = Room().SignedDistance(Eigen::Vector3d(p[0], p[1], p[2]));
    sum += std::abs(p[3] - std::clamp(truth, -1.0, 1.0));
  }
  EXPECT_LT(sum / points.size(), 0.5 * 0.04);
  const cv::Mat slice = cv::imread(out + "/esdf_slice.png");
  EXPECT_GT(slice.cols, 100);
  const auto timing = nlohmann::json::parse(testing::ReadFile(out + "/metrics.json"));
  EXPECT_GT(timing.at("esdf_s").get<double>(), 0.0);
  EXPECT_EQ(timing.at("esdf_voxels").get<std::size_t>(), points.size());
  const std::string config = testing::ReadFile(out + "/config.yaml");
  EXPECT_NE(config.find("allocate_free_space: true"), std::string::npos) << config;
  EXPECT_NE(config.find("slice_height: 0.6"), std::string::npos) << config;
}

void ExpectOneLineError(const std::string& args, const std::string& expected_part, const std::string& out) {
  const auto r = RunCommand(CONFMAP_CLI_PATH, args + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  // Progress lines may precede it; the error is the last line, and the only one.
  const std::size_t at = r.output.find("confmap: error: ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n', at), r.output.size() - 1) << r.output;
  EXPECT_NE(r.output.find(expected_part, at), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/mesh.ply"));
  EXPECT_FALSE(fs::exists(out + "/metrics.json"));
}

TEST(FuseDepthCli, BadInputStopsWithOneLineErrorAndNoOutputs) {
  const std::string seq = WriteSequence("cli_bad");
  const std::string out = testing::FreshTempDir("cli_bad_out") + "/r";
  ExpectOneLineError("fuse-depth --tum /nonexistent " + Intrinsics(), "/nonexistent: not a folder", out);
  ExpectOneLineError("fuse-depth --tum " + seq + " --fx 100 --fy 100 --cx 64", "--cy", out);
  ExpectOneLineError("fuse-depth --tum " + seq + " " + Intrinsics() + " --voxel-size -1", "tsdf.voxel_size", out);
  ExpectOneLineError("fuse-depth --tum " + seq + " " + Intrinsics() + " --weighting best", "--weighting", out);
  ExpectOneLineError("fuse-depth --tum " + seq + " " + Intrinsics() + " --voxel-size 0.001 --esdf --esdf-max-distance 0.1",
                     "MiB of map, more than the ", out);
  ExpectOneLineError("fuse-depth --tum " + seq + " " + Intrinsics() + " --max-memory-mb 0.01",
                     "more than the cap of 0.01 MiB (mapper.max_memory_mb / --max-memory-mb)", out);

  // A pose line that does not parse names file and line.
  std::ofstream(seq + "/groundtruth.txt", std::ios::app) << "101.5 1 2 3 0 0 0\n";
  ExpectOneLineError("fuse-depth --tum " + seq + " " + Intrinsics(), "groundtruth.txt:14:", out);

  // A depth image of the wrong size, half way through the sequence.
  const std::string seq2 = WriteSequence("cli_bad2");
  std::string line, sixth;
  std::ifstream list(seq2 + "/depth.txt");
  for (int i = 0; i < 7 && std::getline(list, line); ++i) sixth = line;
  const std::string image = seq2 + "/" + sixth.substr(sixth.find(' ') + 1);
  cv::imwrite(image, cv::Mat(10, 10, CV_16U, cv::Scalar(1000)));
  ExpectOneLineError("fuse-depth --tum " + seq2 + " " + Intrinsics(), image + ": image is 10x10, expected 128x96", out);
}

// The sequence job's one schema: a simulated EuRoC lap through `run` and the TUM copy of a lap
// through `fuse-depth` report the same figures under the same keys, and fuse-depth writes no key
// that run lacks but its depth input's counts. Both also refuse an option of another input.
TEST(FuseDepthCli, RunAndFuseDepthWriteOneMetricsSchema) {
  const std::string dir = testing::FreshTempDir("one_schema");
  const std::string lap = "simulate --scene tank --frames 6 --width 240 --height 180 --seed 5 ";
  ASSERT_EQ(RunCommand(CONFMAP_CLI_PATH, lap + "--out " + dir + "/euroc").exit_code, 0);
  const auto tum = RunCommand(CONFMAP_CLI_PATH, lap + "--format tum --with-depth --out " + dir + "/tum");
  ASSERT_EQ(tum.exit_code, 0) << tum.output;
  std::ifstream intrinsics(dir + "/tum/intrinsics.txt");
  std::string line;
  while (std::getline(intrinsics, line) && line.rfind('#', 0) == 0) {}
  std::istringstream k(line);
  double fx, fy, cx, cy;
  ASSERT_TRUE(k >> fx >> fy >> cx >> cy) << line;
  std::ostringstream camera;
  camera << std::setprecision(12) << " --fx " << fx << " --fy " << fy << " --cx " << cx << " --cy " << cy;
  const auto run = RunCommand(CONFMAP_CLI_PATH, "run --dataset " + dir + "/euroc --out " + dir + "/run");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto fused = RunCommand(CONFMAP_CLI_PATH, "fuse-depth --tum " + dir + "/tum" + camera.str() + " --out " + dir + "/fd");
  ASSERT_EQ(fused.exit_code, 0) << fused.output;
  const auto a = nlohmann::json::parse(testing::ReadFile(dir + "/run/metrics.json"));
  const auto b = nlohmann::json::parse(testing::ReadFile(dir + "/fd/metrics.json"));
  for (const char* key : {"/frames", "/fps", "/map/surface_voxels", "/map/blocks", "/stage_ms/integration", "/stage_ms/mesh",
                          "/accuracy_mean_m", "/completeness"}) {
    EXPECT_TRUE(a.contains(nlohmann::json::json_pointer(key))) << "run lacks " << key;
    EXPECT_TRUE(b.contains(nlohmann::json::json_pointer(key))) << "fuse-depth lacks " << key;
  }
  for (const auto& [key, value] : b.items()) EXPECT_TRUE(key == "depth_input" || a.contains(key)) << key;
  for (const auto& [key, value] : b["stage_ms"].items()) EXPECT_TRUE(a["stage_ms"].contains(key)) << key;
  // Control: the stereo stages are the run's alone.
  EXPECT_TRUE(a["stage_ms"].contains("stereo"));
  EXPECT_FALSE(b["stage_ms"].contains("stereo"));
  EXPECT_FALSE(a.contains("depth_input"));
  for (const char* file : {"mesh.ply", "surface_voxels.ply", "top.png", "trajectory.txt", "config.yaml"}) {
    EXPECT_TRUE(fs::is_regular_file(dir + "/run/" + file)) << file;
    EXPECT_TRUE(fs::is_regular_file(dir + "/fd/" + file)) << file;
  }
  // An option of another input is refused by name, before anything is written.
  const auto stray = RunCommand(CONFMAP_CLI_PATH, "run --dataset " + dir + "/euroc --depth-topic /depth/image --out " + dir + "/stray");
  EXPECT_NE(stray.exit_code, 0);
  EXPECT_NE(stray.output.find("confmap: error: bag.depth_topic (--depth-topic): applies to --bag input, not to --dataset"),
            std::string::npos) << stray.output;
  EXPECT_FALSE(fs::exists(dir + "/stray/metrics.json"));
}

// Depth runs go through the run's loop, checkpoints and resume included: half the frames saved,
// then resumed with all of them, end with the mesh of the uninterrupted run, to the byte.
TEST(FuseDepthCli, ASavedDepthMapResumesToTheUninterruptedMap) {
  const std::string seq = WriteSequence("cli_resume_seq");
  const std::string dir = testing::FreshTempDir("cli_resume");
  const std::string common = "fuse-depth --tum " + seq + " " + Intrinsics() + " --voxel-size 0.04 --threads 2";
  ASSERT_EQ(RunCommand(CONFMAP_CLI_PATH, common + " --out " + dir + "/whole").exit_code, 0);
  const auto half = RunCommand(CONFMAP_CLI_PATH, common + " --max-frames 6 --save-map " + dir + "/m.cmap --out " + dir + "/half");
  ASSERT_EQ(half.exit_code, 0) << half.output;
  const auto resumed = RunCommand(CONFMAP_CLI_PATH, common + " --resume " + dir + "/m.cmap --out " + dir + "/resumed");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  const auto m = nlohmann::json::parse(testing::ReadFile(dir + "/resumed/metrics.json"));
  EXPECT_EQ(m["frames"], 6);
  EXPECT_EQ(m["resumed"]["frames_in_map"], 6);
  EXPECT_EQ(testing::ReadFile(dir + "/resumed/mesh.ply"), testing::ReadFile(dir + "/whole/mesh.ply"));
  // Control: the half map alone is another mesh.
  EXPECT_NE(testing::ReadFile(dir + "/half/mesh.ply"), testing::ReadFile(dir + "/whole/mesh.ply"));
}

TEST(FuseDepthCli, HelpDocumentsEveryOption) {
  const auto r = RunCommand(CONFMAP_CLI_PATH, "fuse-depth --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--tum", "--fx", "--fy", "--cx", "--cy", "--depth-scale", "--voxel-size", "--truncation",
                           "--max-depth", "--integrator", "--weighting", "--weight-update", "--threads", "--out", "--config",
                           "--esdf", "--esdf-max-distance", "--esdf-variant", "--esdf-slice-height", "--max-memory-mb",
                           "--preset", "--save-map", "--resume", "--max-frames"})
    EXPECT_NE(r.output.find(flag), std::string::npos) << flag;
  EXPECT_NE(r.output.find("confidence_inverse_square"), std::string::npos);
}

}  // namespace
}  // namespace confmap
