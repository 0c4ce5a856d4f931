#include "confmap/sim/dataset.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/fmt/fmt.h>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"
#include "confmap/io/ply.h"
#include "confmap/sim/visibility.h"

namespace confmap::sim {
namespace {

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1})) Fail("{}: PNG encoding failed", path);
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size()); });
}

// 16-bit depth, `scale` units per metre; 0 where there is no surface or it does not fit.
cv::Mat DepthPng(const cv::Mat& depth, double scale) {
  cv::Mat out(depth.size(), CV_16U);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const double value = std::round(depth.at<float>(v, u) * scale);
      out.at<uint16_t>(v, u) = value > 0 && value <= 65535 ? static_cast<uint16_t>(value) : 0;
    }
  return out;
}

Eigen::Quaterniond Rotation(const Transform& T) {
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two signs, always the same
  return q;
}

// Shortest round-trip text of a double, always with a decimal point (YAML and OpenCV then read a
// float, not an integer).
std::string Real(double x) {
  std::string text = fmt::format("{}", x);
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

std::string EurocSensorYaml(const CameraRig& rig, double rate_hz, const Transform& T_BS, const std::string& comment,
                            const std::string& extra = "") {
  const Eigen::Matrix4d M = T_BS.matrix();
  std::string rows;
  for (int r = 0; r < 4; ++r)
    rows += fmt::format("{}{}, {}, {}, {}{}", r == 0 ? "" : "         ", Real(M(r, 0)), Real(M(r, 1)), Real(M(r, 2)),
                        Real(M(r, 3)), r == 3 ? "" : ",\n");
  const PinholeCamera& c = rig.camera;
  return fmt::format(
      "%YAML:1.0\n---\n# General sensor definitions.\nsensor_type: camera\ncomment: {}\n\n"
      "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: [{}]\n\n"
      "# Camera specific definitions.\nrate_hz: {}\nresolution: [{}, {}]\ncamera_model: pinhole\n"
      "intrinsics: [{}, {}, {}, {}] #fu, fv, cu, cv\ndistortion_model: radial-tangential\n"
      "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n{}",
      comment, rows, Real(rate_hz), c.width, c.height, Real(c.fx), Real(c.fy), Real(c.cx), Real(c.cy), extra);
}

std::string Join(const std::string& a, const std::string& b) { return a + "/" + b; }

double RateHz(const Simulation& sim) {
  if (sim.poses.size() < 2) return 10.0;
  return 1e9 * (sim.poses.size() - 1) / static_cast<double>(sim.poses.back().stamp_ns - sim.poses.front().stamp_ns);
}

}  // namespace

GroundTruthWriter::GroundTruthWriter(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir)
    : sim_(sim), range_(options.visible_range), out_dir_(out_dir), mesh_(WorldMesh(sim.world, options.mesh_resolution)),
      seen_(mesh_) {
  EnsureDirectory(out_dir);
  WritePly(Join(out_dir, "ground_truth_mesh.ply"), mesh_);
}

void GroundTruthWriter::Add(std::size_t k, const cv::Mat& depth) {
  seen_.Add(depth, sim_.rig.camera, sim_.poses[k].T_world_cam, range_);
}

DatasetPaths GroundTruthWriter::Finish(const SimulatorOptions& options) {
  DatasetPaths paths{out_dir_, Join(out_dir_, "ground_truth_mesh.ply"), Join(out_dir_, "ground_truth_mesh_visible.ply"),
                     sim_.poses.size()};
  WritePly(paths.visible_mesh, seen_.Seen());
  SimulatorOptions echoed = options;
  WriteTextFileAtomically(Join(out_dir_, "simulation.yaml"), OptionsToYaml(echoed));
  return paths;
}

std::string TumStamp(int64_t stamp_ns) {
  return fmt::format("{}.{:06d}", stamp_ns / 1000000000, static_cast<int>((stamp_ns % 1000000000) / 1000));
}

DatasetPaths WriteEuroc(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir,
                        const Progress& progress) {
  GroundTruthWriter truth(sim, options, out_dir);
  const std::string mav = Join(out_dir, "mav0");
  for (const char* sensor : {"cam0", "cam1", "depth0", "region0"}) EnsureDirectory(Join(Join(mav, sensor), "data"));
  EnsureDirectory(Join(mav, "state_groundtruth_estimate0"));

  std::string index = "#timestamp [ns],filename\n";
  for (std::size_t k = 0; k < sim.poses.size(); ++k) {
    const StereoFrame frame = sim.Render(k);
    const std::string name = fmt::format("{}.png", sim.poses[k].stamp_ns);
    WritePng(Join(mav, "cam0/data/" + name), frame.left);
    WritePng(Join(mav, "cam1/data/" + name), frame.right);
    WritePng(Join(mav, "depth0/data/" + name), DepthPng(frame.depth, 1000.0));
    WritePng(Join(mav, "region0/data/" + name), frame.regions);
    truth.Add(k, frame.depth);
    index += fmt::format("{},{}\n", sim.poses[k].stamp_ns, name);
    if (progress) progress(k + 1, sim.poses.size());
  }

  const double rate = RateHz(sim);
  const std::string scene = sim.world.name;
  WriteTextFileAtomically(Join(mav, "cam0/sensor.yaml"),
                          EurocSensorYaml(sim.rig, rate, Transform::Identity(),
                                          "confmap simulator (" + scene + "), left camera of a rectified stereo pair"));
  WriteTextFileAtomically(Join(mav, "cam1/sensor.yaml"),
                          EurocSensorYaml(sim.rig, rate, sim.rig.T_left_right(),
                                          "confmap simulator (" + scene + "), right camera of a rectified stereo pair"));
  WriteTextFileAtomically(
      Join(mav, "depth0/sensor.yaml"),
      EurocSensorYaml(sim.rig, rate, Transform::Identity(),
                      "confmap simulator (" + scene + "), ground-truth z-depth of cam0, 16-bit PNG",
                      "depth_scale: 1000.0 # PNG value per metre; 0 = no surface\n"));

  std::string gt =
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  const std::size_t n = sim.poses.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Transform& T = sim.poses[k].T_world_cam;
    const Eigen::Vector3d p = T.translation();
    const Eigen::Quaterniond q = Rotation(T);
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // central differences, one-sided at the ends
    if (n > 1) {
      const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
      velocity = (sim.poses[b].T_world_cam.translation() - sim.poses[a].T_world_cam.translation()) /
                 (1e-9 * static_cast<double>(sim.poses[b].stamp_ns - sim.poses[a].stamp_ns));
    }
    gt += fmt::format("{},{},{},{},{},{},{},{},{},{},{},0,0,0,0,0,0\n", sim.poses[k].stamp_ns, p.x(), p.y(), p.z(), q.w(),
                      q.x(), q.y(), q.z(), velocity.x(), velocity.y(), velocity.z());
  }
  WriteTextFileAtomically(Join(mav, "state_groundtruth_estimate0/data.csv"), gt);
  const DatasetPaths paths = truth.Finish(options);
  for (const char* sensor : {"cam0", "cam1", "depth0", "region0"})
    WriteTextFileAtomically(Join(Join(mav, sensor), "data.csv"), index);
  return paths;
}

DatasetPaths WriteTum(const Simulation& sim, const SimulatorOptions& options, const std::string& out_dir,
                      const Progress& progress) {
  GroundTruthWriter truth(sim, options, out_dir);
  EnsureDirectory(Join(out_dir, "rgb"));
  EnsureDirectory(Join(out_dir, "depth"));
  const std::string header = fmt::format("# file: 'confmap simulate, {} scene'\n", sim.world.name);
  std::string rgb = "# grey images: the left camera of a rectified stereo pair\n" + header + "# timestamp filename\n";
  std::string depth = "# depth maps: z-depth, 16-bit PNG, metres x 5000, 0 = no surface\n" + header + "# timestamp filename\n";
  std::string gt = "# ground truth trajectory: camera to world\n" + header + "# timestamp tx ty tz qx qy qz qw\n";
  const bool sensor = sim.depth_sensor.enabled;
  std::string confidence = "# the depth's confidence: 16-bit PNG, confidence x 65535\n" + header + "# timestamp filename\n";
  if (sensor) {
    EnsureDirectory(Join(out_dir, "confidence"));
    depth = "# depth maps: the simulated depth sensor's z-depth, 16-bit PNG, metres x 5000, 0 = none\n" + header +
            "# timestamp filename\n";
  }
  for (std::size_t k = 0; k < sim.poses.size(); ++k) {
    const StereoFrame frame = sim.Render(k);
    const std::string t = TumStamp(sim.poses[k].stamp_ns);
    WritePng(Join(out_dir, "rgb/" + t + ".png"), frame.left);
    if (sensor) {
      const SensorDepth sensed = sim.SenseDepth(k, frame);
      WritePng(Join(out_dir, "depth/" + t + ".png"), DepthPng(sensed.depth, 5000.0));
      cv::Mat confidence_png;
      sensed.confidence.convertTo(confidence_png, CV_16U, 65535.0);
      WritePng(Join(out_dir, "confidence/" + t + ".png"), confidence_png);
      confidence += fmt::format("{} confidence/{}.png\n", t, t);
    } else {
      WritePng(Join(out_dir, "depth/" + t + ".png"), DepthPng(frame.depth, 5000.0));
    }
    truth.Add(k, frame.depth);
    rgb += fmt::format("{} rgb/{}.png\n", t, t);
    depth += fmt::format("{} depth/{}.png\n", t, t);
    const Transform& T = sim.poses[k].T_world_cam;
    const Eigen::Quaterniond q = Rotation(T);
    gt += fmt::format("{} {} {} {} {} {} {} {}\n", t, T.translation().x(), T.translation().y(), T.translation().z(), q.x(),
                      q.y(), q.z(), q.w());
    if (progress) progress(k + 1, sim.poses.size());
  }
  const PinholeCamera& c = sim.rig.camera;
  WriteTextFileAtomically(Join(out_dir, "intrinsics.txt"),
                          fmt::format("# pinhole intrinsics of rgb/ and depth/ in pixels; no distortion\n"
                                      "# fx fy cx cy width height\n{} {} {} {} {} {}\n",
                                      c.fx, c.fy, c.cx, c.cy, c.width, c.height));
  const DatasetPaths paths = truth.Finish(options);
  WriteTextFileAtomically(Join(out_dir, "groundtruth.txt"), gt);
  if (sensor) WriteTextFileAtomically(Join(out_dir, "confidence.txt"), confidence);
  WriteTextFileAtomically(Join(out_dir, "depth.txt"), depth);
  WriteTextFileAtomically(Join(out_dir, "rgb.txt"), rgb);
  return paths;
}

void ClearSimulationFolder(const std::string& out_dir) {
  namespace fs = std::filesystem;
  // Everything WriteEuroc, WriteTum and the bag writer put there.
  static const char* const kWritten[] = {"mav0",          "rgb",          "depth",     "rgb.txt",
                                         "depth.txt",     "confidence",   "confidence.txt",
                                         "groundtruth.txt", "intrinsics.txt", "sequence.bag",
                                         "ground_truth_mesh.ply", "ground_truth_mesh_visible.ply", "simulation.yaml"};
  std::error_code ec;
  const bool ours = fs::exists(Join(out_dir, "simulation.yaml"), ec);
  for (const char* name : kWritten) {
    const std::string path = Join(out_dir, name);
    if (!fs::exists(path, ec)) continue;
    if (!ours)
      Fail("{}: holds a data set that confmap simulate did not write ({}); choose another --out", out_dir, name);
    fs::remove_all(path, ec);
    if (ec) Fail("{}: cannot remove the previous simulation's {}: {}", out_dir, name, ec.message());
  }
}

DatasetPaths WriteDataset(const SimulatorOptions& options, const std::string& out_dir, const Progress& progress) {
  if (out_dir.empty()) Fail("--out: an output folder is required");
  const Simulation sim = MakeSimulation(options);
  switch (options.format) {
    case DatasetFormat::kEuroc:
      return WriteEuroc(sim, options, out_dir, progress);
    case DatasetFormat::kTum:
      return WriteTum(sim, options, out_dir, progress);
    case DatasetFormat::kRosbag:
      break;
  }
  Fail("format: rosbag is written by the ROS support (ros/), which this build lacks (-DCONFMAP_WITH_ROS=ON)");
}

}  // namespace confmap::sim
