#include "confmap/io/euroc.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

// EuRoC's sensor.yaml starts with OpenCV's "%YAML:1.0" directive, which yaml-cpp rejects.
YAML::Node LoadSensorYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail("{}: cannot open (every camera needs a sensor.yaml)", path);
  std::stringstream text;
  std::string line;
  while (std::getline(in, line))  // blanked, not dropped, so yaml-cpp's line numbers stay the file's
    text << (line.rfind("%YAML", 0) == 0 ? "" : line) << "\n";
  try {
    return YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    Fail("{}: line {}: {}", path, e.mark.line + 1, e.msg);
  }
}

std::vector<double> Numbers(const YAML::Node& node, const std::string& path, const char* field, std::size_t count) {
  if (!node || !node.IsSequence() || (count && node.size() != count))
    Fail("{}: {}: expected a list of {} numbers", path, field, count);
  std::vector<double> out;
  for (const auto& v : node) {
    double x;
    if (!YAML::convert<double>::decode(v, x) || !std::isfinite(x))
      Fail("{}: {}: '{}' is not a finite number", path, field, v.Scalar());
    out.push_back(x);
  }
  return out;
}

struct Sensor {
  CameraCalibration calibration;
  Transform T_BS = Transform::Identity();
};

Sensor ReadSensor(const std::string& path) {
  const YAML::Node root = LoadSensorYaml(path);
  if (!root.IsMap()) Fail("{}: expected a map of sensor fields (EuRoC sensor.yaml)", path);
  Sensor s;
  const auto k = Numbers(root["intrinsics"], path, "intrinsics", 4);
  if (!(k[0] > 0 && k[1] > 0 && std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]) && std::isfinite(k[3])))
    Fail("{}: intrinsics: expected positive focal lengths and a finite principal point, got [{}, {}, {}, {}]", path, k[0],
         k[1], k[2], k[3]);
  s.calibration.K = cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
  const auto res = Numbers(root["resolution"], path, "resolution", 2);
  for (double r : res)
    if (!(r >= 1 && r <= 65536) || r != std::floor(r))
      Fail("{}: resolution: expected two whole numbers of pixels in [1, 65536], got [{}, {}]", path, res[0], res[1]);
  s.calibration.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
  if (root["distortion_coefficients"]) s.calibration.distortion = Numbers(root["distortion_coefficients"], path, "distortion_coefficients", 0);
  const YAML::Node model_node = root["distortion_model"];
  if (model_node && !model_node.IsScalar()) Fail("{}: distortion_model: expected a name, got a list or map", path);
  const std::string model = model_node ? model_node.Scalar() : "radial-tangential";
  if (model == "radial-tangential" || model == "radtan" || model == "plumb_bob") {
    s.calibration.model = DistortionModel::kRadtan;
  } else if (model == "equidistant" || model == "fisheye") {
    s.calibration.model = DistortionModel::kEquidistant;
  } else {
    Fail("{}: distortion_model: '{}' is not radial-tangential or equidistant", path, model);
  }
  const YAML::Node tbs = root["T_BS"];
  if (!tbs) Fail("{}: T_BS: missing", path);
  const auto data = Numbers(tbs.IsMap() ? tbs["data"] : tbs, path, "T_BS.data", 16);
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = data[i];
  s.T_BS.matrix() = m;
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 || std::abs(R.determinant() - 1) > 1e-4)
    Fail("{}: T_BS: rotation part is not a rotation", path);
  return s;
}

// A time stamp in nanoseconds: digits only (no sign, exponent or trailing text), so that every
// later difference of two stamps fits in int64.
int64_t ParseStamp(std::string text, const std::string& path, int line) {
  text.erase(0, text.find_first_not_of(" \t"));
  text.erase(text.find_last_not_of(" \t") + 1);
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != std::string::npos ||
      (text.size() == 19 && text > "9223372036854775807"))
    Fail("{}:{}: timestamp is not a non-negative 64-bit integer in nanoseconds: '{}'", path, line, text);
  return std::stoll(text);
}

// `#timestamp [ns],filename` lines.
std::vector<std::pair<int64_t, std::string>> ReadCameraCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail("{}: cannot open (the camera folder needs a data.csv)", path);
  std::vector<std::pair<int64_t, std::string>> rows;
  std::map<int64_t, std::pair<int, std::string>> seen;  // stamp → its first line and file
  std::string line;
  int number = 0, repeated = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) Fail("{}:{}: expected 'timestamp,filename', got '{}'", path, number, line);
    const int64_t stamp = ParseStamp(line.substr(0, comma), path, number);
    std::string name = line.substr(comma + 1);
    name.erase(0, name.find_first_not_of(" \t"));
    // One image is fused once: a row repeated whole is dropped (and said); two images at one stamp
    // cannot both be the camera's frame, so the file is refused.
    if (const auto it = seen.find(stamp); it != seen.end()) {
      if (it->second.second != name)
        Fail("{}:{}: stamp {} is also line {}'s, with another image ({} and {}); one image per stamp", path, number,
             stamp, it->second.first, it->second.second, name);
      ++repeated;
      continue;
    }
    seen.emplace(stamp, std::pair{number, name});
    rows.emplace_back(stamp, name);
  }
  if (repeated > 0) spdlog::warn("{}: {} rows repeat an earlier row; each image is fused once", path, repeated);
  if (rows.empty()) Fail("{}: lists no frames", path);
  std::sort(rows.begin(), rows.end());
  return rows;
}

std::vector<StampedPose> ReadGroundTruthCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail("{}: cannot open", path);
  std::vector<StampedPose> poses;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) {
      if (v.empty()) {
        v.push_back(static_cast<double>(ParseStamp(cell, path, number)));
        continue;
      }
      char* end = nullptr;
      v.push_back(std::strtod(cell.c_str(), &end));
      while (end && (*end == ' ' || *end == '\t')) ++end;
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(v.back()))
        Fail("{}:{}: '{}' is not a finite number", path, number, cell);
    }
    if (v.size() < 8) Fail("{}:{}: expected timestamp, position (3) and quaternion w x y z", path, number);
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) Fail("{}:{}: quaternion is not of unit length (norm {:.6f})", path, number, q.norm());
    Transform T_world_body = Transform::Identity();
    T_world_body.linear() = q.normalized().toRotationMatrix();
    T_world_body.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back({v[0] * 1e-9, T_world_body});
  }
  std::sort(poses.begin(), poses.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return poses;
}

}  // namespace

EurocDataset ReadEuroc(const std::string& dir) {
  EurocDataset data;
  fs::path root(dir);
  if (!fs::is_directory(root)) Fail("{}: not a folder", dir);
  fs::path mav = root / "mav0";
  if (!fs::is_directory(mav)) {
    if (root.filename() == "mav0" || fs::is_directory(root / "cam0")) {
      mav = root;
      root = root.parent_path();
    } else {
      Fail("{}: no mav0/ folder (expected the EuRoC/ASL layout)", dir);
    }
  }
  data.root = root.string();
  for (const char* cam : {"cam0", "cam1"})
    if (!fs::is_directory(mav / cam)) Fail("{}: missing camera folder {}", mav.string(), cam);
  const Sensor s0 = ReadSensor((mav / "cam0" / "sensor.yaml").string());
  const Sensor s1 = ReadSensor((mav / "cam1" / "sensor.yaml").string());
  data.calibration.T_cam0_imu = s0.T_BS.inverse();
  data.calibration.cam0 = s0.calibration;
  data.calibration.cam1 = s1.calibration;
  const Transform T_cam1_cam0 = s1.T_BS.inverse() * s0.T_BS;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) data.calibration.R(r, c) = T_cam1_cam0.linear()(r, c);
    data.calibration.T[r] = T_cam1_cam0.translation()[r];
  }
  data.calibration.source = (mav / "cam0" / "sensor.yaml").string();
  ValidateStereoCalibration(data.calibration);

  const std::string csv0 = (mav / "cam0" / "data.csv").string(), csv1 = (mav / "cam1" / "data.csv").string();
  const auto left = ReadCameraCsv(csv0);
  const auto right = ReadCameraCsv(csv1);
  std::size_t j = 0, unpaired = 0;
  int64_t first_unpaired = 0;
  for (const auto& [stamp, name] : left) {
    while (j < right.size() && right[j].first < stamp - 1000000) ++j;
    if (j < right.size() && std::llabs(right[j].first - stamp) <= 1000000) {
      data.frames.push_back({stamp, (mav / "cam0" / "data" / name).string(), (mav / "cam1" / "data" / right[j].second).string()});
    } else if (unpaired++ == 0) {
      first_unpaired = stamp;
    }
  }
  if (unpaired > 0)
    Fail("{}: {} of {} left frames have no right frame within 1 ms in {} (first at {} ns)", csv0, unpaired, left.size(),
         csv1, first_unpaired);

  const fs::path gt = mav / "state_groundtruth_estimate0" / "data.csv";
  if (fs::exists(gt)) data.ground_truth_body = ReadGroundTruthCsv(gt.string());
  for (const char* name : {"ground_truth_mesh_visible.ply", "ground_truth_mesh.ply"})
    if (data.ground_truth_mesh.empty() && fs::exists(root / name)) data.ground_truth_mesh = (root / name).string();
  return data;
}

Transform InterpolatePose(const std::vector<StampedPose>& poses, double time, const std::string& source, double slack) {
  if (poses.empty()) Fail("{}: no poses", source);
  if (time < poses.front().time - slack || time > poses.back().time + slack)
    Fail("{}: trajectory covers {:.6f}–{:.6f} s, not the frame at {:.6f} s", source, poses.front().time, poses.back().time,
         time);
  auto it = std::lower_bound(poses.begin(), poses.end(), time, [](const StampedPose& p, double t) { return p.time < t; });
  if (it == poses.begin()) return poses.front().T_world_frame;
  if (it == poses.end()) return poses.back().T_world_frame;
  const StampedPose& b = *it;
  const StampedPose& a = *std::prev(it);
  const double s = b.time > a.time ? (time - a.time) / (b.time - a.time) : 0.0;
  Transform out = Transform::Identity();
  const Eigen::Quaterniond qa(a.T_world_frame.rotation()), qb(b.T_world_frame.rotation());
  out.linear() = qa.slerp(s, qb).toRotationMatrix();
  out.translation() = (1 - s) * a.T_world_frame.translation() + s * b.T_world_frame.translation();
  return out;
}

}  // namespace confmap
