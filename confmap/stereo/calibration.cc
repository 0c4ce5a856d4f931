#include "confmap/stereo/calibration.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/core/persistence.hpp>
#include <yaml-cpp/yaml.h>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {

const std::vector<std::pair<DistortionModel, std::string>>& EnumNames<DistortionModel>::Get() {
  static const std::vector<std::pair<DistortionModel, std::string>> names = {
      {DistortionModel::kRadtan, "radtan"}, {DistortionModel::kEquidistant, "equidistant"}};
  return names;
}

void CheckRotation(const cv::Matx33d& R, const std::string& what) {
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(R.val[i])) Fail("{}: R has a non-finite entry", what);
  const double orthogonality = cv::norm(R.t() * R - cv::Matx33d::eye(), cv::NORM_INF);
  const double det = cv::determinant(R);
  if (orthogonality > 1e-4 || std::abs(det - 1.0) > 1e-4)
    Fail("{}: not a rotation matrix (max |RᵀR − I| = {:.3g}, det R = {:.6g})", what, orthogonality, det);
}

namespace {

void CheckCamera(const CameraCalibration& cam, const std::string& what) {
  const double fx = cam.K(0, 0), fy = cam.K(1, 1);
  if (!(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy)))
    Fail("{}: focal lengths must be positive, got fx = {}, fy = {}", what, fx, fy);
  if (!std::isfinite(cam.K(0, 2)) || !std::isfinite(cam.K(1, 2))) Fail("{}: principal point must be finite", what);
  for (double d : cam.distortion)
    if (!std::isfinite(d)) Fail("{}: distortion coefficients must be finite", what);
  if (cam.model == DistortionModel::kEquidistant && cam.distortion.size() != 4)
    Fail("{}: equidistant distortion needs 4 coefficients, got {}", what, cam.distortion.size());
  if (cam.model == DistortionModel::kRadtan && cam.distortion.size() != 4 && cam.distortion.size() != 5 &&
      cam.distortion.size() != 8 && cam.distortion.size() != 12 && cam.distortion.size() != 14 &&
      !cam.distortion.empty())
    Fail("{}: radtan distortion needs 4, 5, 8, 12 or 14 coefficients, got {}", what, cam.distortion.size());
}

}  // namespace

void ValidateStereoCalibration(const StereoCalibration& c) {
  CheckCamera(c.cam0, c.source + ": cam0");
  CheckCamera(c.cam1, c.source + ": cam1");
  CheckRotation(c.R, c.source + ": R");
  if (c.cam0.model != c.cam1.model) Fail("{}: both cameras must use the same distortion model", c.source);
  const double baseline = cv::norm(c.T);
  if (!(baseline > 0) || !std::isfinite(baseline)) Fail("{}: T: the baseline must be non-zero and finite", c.source);
}

namespace {

// ---- Kalibr camchain YAML --------------------------------------------------------------------

std::vector<double> KalibrList(const YAML::Node& cam, const std::string& where, const char* key, std::size_t size) {
  const YAML::Node node = cam[key];
  if (!node) Fail("{}.{}: missing", where, key);
  if (!node.IsSequence() || (size > 0 && node.size() != size))
    Fail("{}.{}: expected a list of {} numbers", where, key, size);
  std::vector<double> out;
  for (const auto& v : node) {
    try {
      out.push_back(v.as<double>());
    } catch (const YAML::Exception&) {
      Fail("{}.{}: expected numbers, got '{}'", where, key, v.Scalar());
    }
  }
  return out;
}

CameraCalibration KalibrCamera(const YAML::Node& root, const std::string& path, const char* name) {
  const std::string where = path + ": " + name;
  const YAML::Node cam = root[name];
  if (!cam || !cam.IsMap()) Fail("{}: missing the camera (expected a map)", where);
  if (cam["camera_model"] && cam["camera_model"].Scalar() != "pinhole")
    Fail("{}.camera_model: only 'pinhole' is supported, got '{}'", where, cam["camera_model"].Scalar());
  CameraCalibration out;
  const std::vector<double> k = KalibrList(cam, where, "intrinsics", 4);
  out.K = cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
  if (!cam["distortion_model"]) Fail("{}.distortion_model: missing", where);
  out.model = EnumFromString<DistortionModel>(cam["distortion_model"].Scalar(), where + ".distortion_model");
  out.distortion = KalibrList(cam, where, "distortion_coeffs", 4);
  const std::vector<double> res = KalibrList(cam, where, "resolution", 2);
  out.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
  if (out.size.width <= 0 || out.size.height <= 0) Fail("{}.resolution: expected positive width and height", where);
  return out;
}

// A 4x4 homogeneous rigid transform written as 4 rows of 4 numbers.
Transform KalibrTransform(const YAML::Node& node, const std::string& where) {
  if (!node.IsSequence() || node.size() != 4) Fail("{}: expected a 4x4 matrix (4 rows of 4 numbers)", where);
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i) {
    if (!node[i].IsSequence() || node[i].size() != 4) Fail("{}: row {} is not 4 numbers", where, i + 1);
    for (int j = 0; j < 4; ++j) {
      if (!YAML::convert<double>::decode(node[i][j], m(i, j)) || !std::isfinite(m(i, j)))
        Fail("{}: row {} column {} is not a finite number", where, i + 1, j + 1);
    }
  }
  cv::Matx33d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = m(i, j);
  CheckRotation(R, where);
  Transform T = Transform::Identity();
  T.linear() = m.topLeftCorner<3, 3>();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

// T_cam_imu of one camera: Kalibr's own key, or OpenVINS's T_imu_cam (its inverse).
std::optional<Transform> KalibrCamFromImu(const YAML::Node& cam, const std::string& where) {
  if (cam["T_cam_imu"]) return KalibrTransform(cam["T_cam_imu"], where + ".T_cam_imu");
  if (cam["T_imu_cam"]) return KalibrTransform(cam["T_imu_cam"], where + ".T_imu_cam").inverse();
  return std::nullopt;
}

StereoCalibration LoadKalibr(const std::string& path, const YAML::Node& root) {
  StereoCalibration c;
  c.source = path;
  c.cam0 = KalibrCamera(root, path, "cam0");
  if (!root["cam1"]) Fail("{}: cam1: missing; a stereo rig needs cam0 and cam1, this file describes one camera", path);
  c.cam1 = KalibrCamera(root, path, "cam1");
  const std::optional<Transform> T_cam0_imu = KalibrCamFromImu(root["cam0"], path + ": cam0");
  const std::optional<Transform> T_cam1_imu = KalibrCamFromImu(root["cam1"], path + ": cam1");
  const std::string where = path + ": cam1.T_cn_cnm1";
  Transform T_cam1_cam0;
  if (root["cam1"]["T_cn_cnm1"]) {
    T_cam1_cam0 = KalibrTransform(root["cam1"]["T_cn_cnm1"], where);
  } else if (T_cam0_imu && T_cam1_imu) {
    T_cam1_cam0 = *T_cam1_imu * T_cam0_imu->inverse();
  } else {
    Fail("{}: missing (the 4x4 transform from cam0 to cam1; without it both cameras need T_cam_imu or T_imu_cam)",
         where);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c.R(i, j) = T_cam1_cam0.linear()(i, j);
    c.T[i] = T_cam1_cam0.translation()[i];
  }
  c.T_cam0_imu = T_cam0_imu;
  return c;
}

// ---- OpenCV FileStorage (YAML or XML) --------------------------------------------------------

cv::Mat ReadMatrix(const cv::FileStorage& fs, const std::string& path, std::initializer_list<const char*> keys,
                   int rows, int cols) {
  std::string name = *keys.begin();
  cv::FileNode node;
  for (const char* key : keys) {
    node = fs[key];
    if (!node.empty()) {
      name = key;
      break;
    }
  }
  if (node.empty()) Fail("{}: {}: missing", path, name);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    Fail("{}: {}: not a matrix", path, name);
  }
  if (m.empty()) Fail("{}: {}: not a matrix", path, name);
  m.convertTo(m, CV_64F);
  if (rows > 0 && m.total() != static_cast<std::size_t>(rows * cols))
    Fail("{}: {}: expected {}x{}, got {}x{}", path, name, rows, cols, m.rows, m.cols);
  return m.reshape(1, rows > 0 ? rows : 1);
}

StereoCalibration LoadOpenCv(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    Fail("{}: cannot parse the OpenCV calibration file", path);
  }
  if (!fs.isOpened()) Fail("{}: cannot open the calibration file", path);
  StereoCalibration c;
  c.source = path;
  DistortionModel model = DistortionModel::kRadtan;
  if (!fs["distortion_model"].empty()) {
    if (!fs["distortion_model"].isString()) Fail("{}: distortion_model: expected a name", path);
    model = EnumFromString<DistortionModel>(static_cast<std::string>(fs["distortion_model"]), path + ": distortion_model");
  }
  cv::Size size;
  if (!fs["image_width"].empty() || !fs["image_height"].empty()) {
    if (!fs["image_width"].isInt() || !fs["image_height"].isInt())
      Fail("{}: image_width / image_height: expected two integers", path);
    size = cv::Size(static_cast<int>(fs["image_width"]), static_cast<int>(fs["image_height"]));
    if (size.width <= 0 || size.height <= 0) Fail("{}: image_width / image_height: must be positive", path);
  }
  auto camera = [&](const char* k, const char* m, const char* d) {
    CameraCalibration cam;
    cam.K = cv::Matx33d(ReadMatrix(fs, path, {k, m}, 3, 3));
    const cv::Mat dist = ReadMatrix(fs, path, {d}, 0, 0);
    cam.distortion.assign(dist.begin<double>(), dist.end<double>());
    cam.model = model;
    cam.size = size;
    return cam;
  };
  c.cam0 = camera("K1", "M1", "D1");
  c.cam1 = camera("K2", "M2", "D2");
  c.R = cv::Matx33d(ReadMatrix(fs, path, {"R"}, 3, 3));
  const cv::Mat t = ReadMatrix(fs, path, {"T"}, 3, 1);
  c.T = cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  CheckRotation(c.R, path + ": R");
  return c;
}

// The file as a Kalibr camchain if it is one: YAML (a leading `%YAML` directive line, which
// OpenCV writes and yaml-cpp rejects, is dropped) whose root holds a `cam0` map. A file that names
// cam0 but does not parse gets the YAML error; any other file is left to the OpenCV reader.
std::optional<YAML::Node> KalibrRoot(const std::string& path) {
  std::ifstream in(path);
  if (!in || std::filesystem::is_directory(path)) Fail("{}: cannot open the calibration file", path);
  std::stringstream text;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (first && line.rfind("%YAML", 0) == 0) line.clear();
    first = false;
    text << line << "\n";
  }
  const std::string content = text.str();
  if (content.find("<?xml") != std::string::npos || content.find("<opencv_storage") != std::string::npos)
    return std::nullopt;
  try {
    YAML::Node root = YAML::Load(content);
    if (root.IsMap() && root["cam0"] && root["cam0"].IsMap()) return root;
  } catch (const YAML::Exception& e) {
    if (content.find("cam0:") != std::string::npos) Fail("{}: line {}: {}", path, e.mark.line + 1, e.msg);
  }
  return std::nullopt;
}

}  // namespace

StereoCalibration LoadStereoCalibration(const std::string& path) {
  const std::optional<YAML::Node> kalibr = KalibrRoot(path);
  StereoCalibration c = kalibr ? LoadKalibr(path, *kalibr) : LoadOpenCv(path);
  ValidateStereoCalibration(c);
  return c;
}

void SaveStereoCalibration(const std::string& path, const StereoCalibration& c) {
  const bool xml = path.size() >= 4 && path.compare(path.size() - 4, 4, ".xml") == 0;
  cv::FileStorage fs(xml ? ".xml" : ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "distortion_model" << EnumToString(c.cam0.model);
  if (!c.cam0.size.empty()) fs << "image_width" << c.cam0.size.width << "image_height" << c.cam0.size.height;
  fs << "K1" << cv::Mat(c.cam0.K) << "D1" << cv::Mat(c.cam0.distortion, true).reshape(1, 1);
  fs << "K2" << cv::Mat(c.cam1.K) << "D2" << cv::Mat(c.cam1.distortion, true).reshape(1, 1);
  fs << "R" << cv::Mat(c.R) << "T" << cv::Mat(c.T);
  WriteTextFileAtomically(path, fs.releaseAndGetString());
}

}  // namespace confmap
