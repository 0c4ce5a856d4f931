#include "confmap/sim/dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "confmap/io/ply.h"

namespace confmap::sim {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("confmap_sim_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir.string();
}

SimulatorOptions Small(SceneKind scene, DatasetFormat format) {
  SimulatorOptions o;
  o.scene = scene;
  o.format = format;
  o.seed = 3;
  o.camera.width = 120;
  o.camera.height = 90;
  o.trajectory.frames = 4;
  o.mesh_resolution = 0.5;
  o.fjord.cell = 0.25;
  return o;
}

std::vector<std::vector<std::string>> ReadTable(const std::string& path, char separator) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> row;
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, separator)) row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// EuRoC's sensor.yaml starts with OpenCV's "%YAML:1.0", which yaml-cpp does not take.
YAML::Node ReadSensorYaml(const std::string& path) {
  std::string text = ReadFile(path);
  EXPECT_EQ(text.rfind("%YAML:1.0\n---\n", 0), 0u);
  return YAML::Load(text.substr(text.find('\n') + 1));
}

void ExpectNoTemporaries(const std::string& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(Dataset, EurocLayoutParsesBackToTheSimulation) {
  const SimulatorOptions o = Small(SceneKind::kTank, DatasetFormat::kEuroc);
  const std::string dir = TempDir("euroc");
  const DatasetPaths paths = WriteDataset(o, dir);
  EXPECT_EQ(paths.frames, 4u);
  const Simulation sim = MakeSimulation(o);
  const std::string mav = dir + "/mav0/";

  for (const char* cam : {"cam0", "cam1"}) {
    const auto index = ReadTable(mav + cam + "/data.csv", ',');
    ASSERT_EQ(index.size(), 4u);
    const YAML::Node sensor = ReadSensorYaml(mav + cam + "/sensor.yaml");
    const auto intrinsics = sensor["intrinsics"].as<std::vector<double>>();
    ASSERT_EQ(intrinsics.size(), 4u);
    EXPECT_DOUBLE_EQ(intrinsics[0], sim.rig.camera.fx);
    EXPECT_DOUBLE_EQ(intrinsics[2], sim.rig.camera.cx);
    EXPECT_EQ(sensor["resolution"].as<std::vector<int>>(), (std::vector<int>{120, 90}));
    EXPECT_EQ(sensor["distortion_coefficients"].as<std::vector<double>>(), std::vector<double>(4, 0.0));
    const auto T = sensor["T_BS"]["data"].as<std::vector<double>>();
    ASSERT_EQ(T.size(), 16u);
    EXPECT_DOUBLE_EQ(T[3], std::string(cam) == "cam1" ? 0.1 : 0.0);  // the right camera sits +baseline along x
    EXPECT_DOUBLE_EQ(sensor["rate_hz"].as<double>(), 10.0);
  }
  const auto index = ReadTable(mav + "cam0/data.csv", ',');
  const auto gt = ReadTable(mav + "state_groundtruth_estimate0/data.csv", ',');
  ASSERT_EQ(gt.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const int64_t stamp = sim.poses[k].stamp_ns;
    EXPECT_EQ(std::stoll(index[k][0]), stamp);
    EXPECT_EQ(index[k][1], std::to_string(stamp) + ".png");
    ASSERT_EQ(gt[k].size(), 17u);
    EXPECT_EQ(std::stoll(gt[k][0]), stamp);
    const Eigen::Vector3d p(std::stod(gt[k][1]), std::stod(gt[k][2]), std::stod(gt[k][3]));
    const Eigen::Quaterniond q(std::stod(gt[k][4]), std::stod(gt[k][5]), std::stod(gt[k][6]), std::stod(gt[k][7]));
    EXPECT_NEAR((p - sim.poses[k].T_world_cam.translation()).norm(), 0, 1e-12);
    EXPECT_NEAR((q.toRotationMatrix() - sim.poses[k].T_world_cam.rotation()).norm(), 0, 1e-12);

    const StereoFrame frame = sim.Render(k);
    const std::string name = index[k][1];
    EXPECT_EQ(cv::norm(cv::imread(mav + "cam0/data/" + name, cv::IMREAD_UNCHANGED), frame.left, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(cv::imread(mav + "cam1/data/" + name, cv::IMREAD_UNCHANGED), frame.right, cv::NORM_INF), 0);
    const cv::Mat depth = cv::imread(mav + "depth0/data/" + name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16U);
    const cv::Mat truth = RenderDepth(sim.world.scene, sim.rig.camera, sim.poses[k].T_world_cam);
    cv::Mat metres;
    depth.convertTo(metres, CV_32F, 1e-3);
    EXPECT_LE(cv::norm(metres, truth, cv::NORM_INF), 0.0005 + 1e-6);  // millimetres, rounded
    const cv::Mat regions = cv::imread(mav + "region0/data/" + name, cv::IMREAD_UNCHANGED);
    EXPECT_EQ(cv::norm(regions, frame.regions, cv::NORM_INF), 0);
  }
  const Mesh mesh = ReadPlyMesh(paths.mesh);
  EXPECT_GT(mesh.triangles.size(), 1000u);
  const Mesh visible = ReadPlyMesh(paths.visible_mesh);  // four frames see a small part of the tank
  EXPECT_GT(visible.triangles.size(), 100u);
  EXPECT_LT(visible.triangles.size(), mesh.triangles.size() / 2);
  // The echoed options load back into the same options.
  SimulatorOptions echoed;
  LoadOptionsFile(dir + "/simulation.yaml", echoed);
  EXPECT_EQ(OptionsToYaml(echoed), ReadFile(dir + "/simulation.yaml"));
  ExpectNoTemporaries(dir);
  fs::remove_all(dir);
}

TEST(Dataset, TumLayoutParsesBackToTheSimulation) {
  const SimulatorOptions o = Small(SceneKind::kFjord, DatasetFormat::kTum);
  const std::string dir = TempDir("tum");
  WriteDataset(o, dir);
  const Simulation sim = MakeSimulation(o);
  const auto rgb = ReadTable(dir + "/rgb.txt", ' '), depth = ReadTable(dir + "/depth.txt", ' ');
  const auto gt = ReadTable(dir + "/groundtruth.txt", ' '), intrinsics = ReadTable(dir + "/intrinsics.txt", ' ');
  ASSERT_EQ(rgb.size(), 4u);
  ASSERT_EQ(depth.size(), 4u);
  ASSERT_EQ(gt.size(), 4u);
  ASSERT_EQ(intrinsics.size(), 1u);
  ASSERT_EQ(intrinsics[0].size(), 6u);
  EXPECT_DOUBLE_EQ(std::stod(intrinsics[0][0]), sim.rig.camera.fx);
  EXPECT_DOUBLE_EQ(std::stod(intrinsics[0][3]), sim.rig.camera.cy);
  EXPECT_EQ(ReadFile(dir + "/groundtruth.txt").rfind("# ground truth trajectory", 0), 0u);
  for (std::size_t k = 0; k < 4; ++k) {
    const double t = sim.poses[k].stamp_ns * 1e-9;
    EXPECT_NEAR(std::stod(rgb[k][0]), t, 1e-6);
    EXPECT_EQ(rgb[k][1], "rgb/" + rgb[k][0] + ".png");
    EXPECT_EQ(depth[k][1], "depth/" + rgb[k][0] + ".png");
    ASSERT_EQ(gt[k].size(), 8u);
    EXPECT_NEAR(std::stod(gt[k][0]), t, 1e-6);
    const Eigen::Vector3d p(std::stod(gt[k][1]), std::stod(gt[k][2]), std::stod(gt[k][3]));
    const Eigen::Quaterniond q(std::stod(gt[k][7]), std::stod(gt[k][4]), std::stod(gt[k][5]), std::stod(gt[k][6]));
    EXPECT_NEAR((p - sim.poses[k].T_world_cam.translation()).norm(), 0, 1e-12);
    EXPECT_NEAR((q.toRotationMatrix() - sim.poses[k].T_world_cam.rotation()).norm(), 0, 1e-12);
    const cv::Mat d = cv::imread(dir + "/" + depth[k][1], cv::IMREAD_UNCHANGED);
    ASSERT_EQ(d.type(), CV_16U);
    cv::Mat metres;
    d.convertTo(metres, CV_32F, 1.0 / 5000);
    const cv::Mat truth = RenderDepth(sim.world.scene, sim.rig.camera, sim.poses[k].T_world_cam);
    cv::Mat in_range = (truth > 0) & (truth < 13.0);
    cv::Mat error;
    cv::absdiff(metres, truth, error);
    double worst;
    cv::minMaxLoc(error, nullptr, &worst, nullptr, nullptr, in_range);
    EXPECT_LE(worst, 0.0001 + 1e-6);
    EXPECT_EQ(cv::countNonZero(d == 0), cv::countNonZero(truth == 0) + cv::countNonZero(truth >= 13.107));
    EXPECT_EQ(cv::norm(cv::imread(dir + "/" + rgb[k][1], cv::IMREAD_UNCHANGED), sim.Render(k).left, cv::NORM_INF), 0);
  }
  EXPECT_TRUE(fs::exists(dir + "/ground_truth_mesh.ply"));
  EXPECT_TRUE(fs::exists(dir + "/ground_truth_mesh_visible.ply"));
  ExpectNoTemporaries(dir);
  fs::remove_all(dir);
}

TEST(Dataset, SameSeedWritesTheSameBytes) {
  const SimulatorOptions o = Small(SceneKind::kTank, DatasetFormat::kEuroc);
  const std::string a = TempDir("same_a"), b = TempDir("same_b");
  WriteDataset(o, a);
  WriteDataset(o, b);
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = fs::relative(entry.path(), a).string();
    EXPECT_EQ(ReadFile(entry.path().string()), ReadFile(b + "/" + rel)) << rel;
  }
  SimulatorOptions other = o;
  other.seed = 4;
  const std::string c = TempDir("other");
  WriteDataset(other, c);
  EXPECT_NE(ReadFile(a + "/mav0/cam0/data/1000000000.png"), ReadFile(c + "/mav0/cam0/data/1000000000.png"));
  for (const auto& dir : {a, b, c}) fs::remove_all(dir);
}

TEST(Dataset, BadOptionsNameTheOptionAndWriteNothing) {
  auto message = [](const SimulatorOptions& o) -> std::string {
    try {
      Validate(o);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  SimulatorOptions o;
  o.image.turbidity = -1;
  EXPECT_NE(message(o).find("image.turbidity"), std::string::npos) << message(o);
  o = {};
  o.camera.width = 4;
  EXPECT_NE(message(o).find("camera.width"), std::string::npos) << message(o);
  o = {};
  o.tank.length = 2;
  EXPECT_NE(message(o).find("tank.length"), std::string::npos) << message(o);
  o = {};
  o.trajectory.laps = 0;
  EXPECT_NE(message(o).find("trajectory.laps"), std::string::npos) << message(o);

  o = {};
  o.image.supersample = 0;
  const std::string dir = TempDir("bad");
  EXPECT_THROW(WriteDataset(o, dir), Error);
  EXPECT_FALSE(fs::exists(dir));

  // Unknown keys in a config file are refused with their path.
  const std::string config = TempDir("config.yaml");
  std::ofstream(config) << "image:\n  turbidty: 0.3\n";
  SimulatorOptions loaded;
  try {
    LoadOptionsFile(config, loaded);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("turbidty"), std::string::npos) << e.what();
  }
  fs::remove(config);
}

}  // namespace
}  // namespace confmap::sim
