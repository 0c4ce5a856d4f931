#include "confmap/stereo/calibration.h"

#include <algorithm>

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
  // Outside this no rig maps anything (depth f·B/d leaves every range); most often it is a unit
  // slip, millimetres for metres.
  if (baseline < 1e-3 || baseline > 100)
    Fail("{}: T: the baseline is {} m, outside [0.001, 100] m (T is in metres)", c.source, baseline);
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
  for (double r : res)
    if (!(r >= 1 && r <= 65536) || r != std::floor(r))
      Fail("{}.resolution: expected two whole numbers of pixels in [1, 65536], got [{}, {}]", where, res[0], res[1]);
  out.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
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

// ---- OpenCV stereo layout (YAML or XML) -----------------------------------------------------
// K1, D1, K2, D2 (or M1, M2 for K), R, T as opencv-matrix nodes, optional distortion_model and
// image_width / image_height, read through one of two parsers with the same interface: yaml-cpp
// for YAML, since OpenCV 4.6's own YAML parser loops forever on some malformed files
// (tests/fuzz/corpus/calibration_fuzz/opencv_parser_hangs*.yaml), and cv::FileStorage for XML.

// An opencv-matrix node's claimed shape and its numbers.
struct MatrixNode {
  bool valid = false;  // a map with integer rows and cols and a list of numbers
  long long rows = 0, cols = 0;
  std::vector<double> data;
};

class YamlFields {
 public:
  explicit YamlFields(YAML::Node root) : root_(std::move(root)) {}
  bool Has(const char* key) const { return static_cast<bool>(root_[key]); }
  std::optional<std::string> Name(const char* key) const {
    const YAML::Node n = root_[key];
    if (!n.IsScalar()) return std::nullopt;
    return n.Scalar();
  }
  std::optional<long long> Integer(const char* key) const {
    long long v = 0;
    if (!root_[key].IsScalar() || !YAML::convert<long long>::decode(root_[key], v)) return std::nullopt;
    return v;
  }
  MatrixNode Matrix(const char* key) const {
    MatrixNode m;
    const YAML::Node n = root_[key];
    if (!n.IsMap() || !n["data"].IsSequence() || !n["rows"].IsScalar() || !n["cols"].IsScalar() ||
        !YAML::convert<long long>::decode(n["rows"], m.rows) || !YAML::convert<long long>::decode(n["cols"], m.cols))
      return m;
    if (n["data"].size() > 256) return m;
    for (const YAML::Node& v : n["data"]) {
      double x = 0;
      if (!v.IsScalar() || !YAML::convert<double>::decode(v, x)) return m;
      m.data.push_back(x);
    }
    m.valid = true;
    return m;
  }

 private:
  YAML::Node root_;
};

class XmlFields {
 public:
  explicit XmlFields(const cv::FileStorage& fs) : fs_(fs) {}
  bool Has(const char* key) const { return !fs_[key].empty(); }
  std::optional<std::string> Name(const char* key) const {
    if (!fs_[key].isString()) return std::nullopt;
    return static_cast<std::string>(fs_[key]);
  }
  std::optional<long long> Integer(const char* key) const {
    if (!fs_[key].isInt()) return std::nullopt;
    return static_cast<int>(fs_[key]);
  }
  MatrixNode Matrix(const char* key) const {
    MatrixNode m;
    const cv::FileNode n = fs_[key];
    if (!n.isMap() || !n["rows"].isInt() || !n["cols"].isInt() || !n["data"].isSeq() || n["data"].size() > 256) return m;
    m.rows = static_cast<int>(n["rows"]);
    m.cols = static_cast<int>(n["cols"]);
    for (const cv::FileNode& v : n["data"]) {
      if (!v.isReal() && !v.isInt()) return m;
      m.data.push_back(static_cast<double>(v));
    }
    m.valid = true;
    return m;
  }

 private:
  const cv::FileStorage& fs_;
};

// The first of `keys` present as a rows × cols matrix (rows = 0: any shape, returned as one row).
template <class Fields>
cv::Mat ReadMatrix(const Fields& fields, const std::string& path, std::initializer_list<const char*> keys, int rows,
                   int cols) {
  const char* name = *keys.begin();
  for (const char* key : keys) {
    if (fields.Has(key)) {
      name = key;
      break;
    }
  }
  if (!fields.Has(name)) Fail("{}: {}: missing", path, name);
  const MatrixNode m = fields.Matrix(name);
  if (!m.valid) Fail("{}: {}: not a matrix (expected rows, cols, dt and a list of at most 256 numbers)", path, name);
  if (m.rows < 1 || m.cols < 1 || m.rows > 16 || m.cols > 16 || static_cast<std::size_t>(m.rows * m.cols) != m.data.size())
    Fail("{}: {}: claims {}x{} but holds {} numbers", path, name, m.rows, m.cols, m.data.size());
  if (rows > 0 && m.data.size() != static_cast<std::size_t>(rows * cols))
    Fail("{}: {}: expected {}x{}, got {}x{}", path, name, rows, cols, m.rows, m.cols);
  for (double x : m.data)
    if (!std::isfinite(x)) Fail("{}: {}: holds a number that is not finite", path, name);
  return cv::Mat(m.data, true).reshape(1, rows > 0 ? rows : 1);
}

template <class Fields>
StereoCalibration LoadOpenCvLayout(const Fields& fs, const std::string& path) {
  StereoCalibration c;
  c.source = path;
  DistortionModel model = DistortionModel::kRadtan;
  if (fs.Has("distortion_model")) {
    const std::optional<std::string> name = fs.Name("distortion_model");
    if (!name) Fail("{}: distortion_model: expected a name", path);
    model = EnumFromString<DistortionModel>(*name, path + ": distortion_model");
  }
  cv::Size size;
  if (fs.Has("image_width") || fs.Has("image_height")) {
    const std::optional<long long> w = fs.Integer("image_width"), h = fs.Integer("image_height");
    if (!w || !h) Fail("{}: image_width / image_height: expected two integers", path);
    if (*w < 1 || *h < 1 || *w > 65536 || *h > 65536)
      Fail("{}: image_width / image_height: must be in [1, 65536], got {} x {}", path, *w, *h);
    size = cv::Size(static_cast<int>(*w), static_cast<int>(*h));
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

StereoCalibration LoadOpenCvXml(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const std::exception&) {  // cv::Exception, and std::length_error from OpenCV 4.6's parser
    Fail("{}: cannot parse the OpenCV calibration file", path);
  }
  if (!fs.isOpened()) Fail("{}: cannot open the calibration file", path);
  if (!fs.root().isMap()) Fail("{}: expected a map of calibration fields at the top level", path);
  return LoadOpenCvLayout(XmlFields(fs), path);
}

// The file's format, told by content: XML (OpenCV FileStorage) when it starts with `<`, or else YAML (a leading `%YAML`
// directive line, which OpenCV writes and yaml-cpp rejects, is dropped) whose root holds a `cam0`
// map (Kalibr) or the OpenCV layout. A file that is neither gets yaml-cpp's error and its line.
StereoCalibration LoadAnyFormat(const std::string& path) {
  std::ifstream in(path);
  if (!in || std::filesystem::is_directory(path)) Fail("{}: cannot open the calibration file", path);
  std::stringstream text;
  std::string line;
  bool first = true;
  bool xml = false;
  std::size_t offset = 0;
  while (std::getline(in, line)) {
    // A calibration is text. OpenCV 4.6's XML parser dereferences a null pointer on some files
    // holding NUL bytes, so those are refused here, before any parser sees them.
    if (const std::size_t nul = line.find('\0'); nul != std::string::npos)
      Fail("{}: not a text file (NUL byte at offset {})", path, offset + nul);
    offset += line.size() + 1;
    if (first) {
      // OpenCV picks its parser from the first characters too, so only a file that starts as XML
      // reaches it (and it then parses XML, not YAML).
      const std::size_t start = line.find_first_not_of(" \t\r");
      xml = start != std::string::npos && line.compare(start, 1, "<") == 0;
      if (line.rfind("%YAML", 0) == 0) line.clear();
    }
    first = false;
    text << line << "\n";
  }
  const std::string content = text.str();
  if (xml) {
    // OpenCV 4.6's XML parser also reads past the end of a file cut off inside a tag (found by
    // fuzzing); every file FileStorage writes ends with its closing root tag.
    const std::size_t last = content.find_last_not_of(" \t\r\n");
    const std::string close = "</opencv_storage>";
    if (last == std::string::npos || last + 1 < close.size() || content.compare(last + 1 - close.size(), close.size(), close) != 0)
      Fail("{}: the OpenCV calibration file is cut off (it does not end with {})", path, close);
    return LoadOpenCvXml(path);
  }
  YAML::Node root;
  try {
    root = YAML::Load(content);
  } catch (const YAML::Exception& e) {
    Fail("{}: line {}: {}", path, e.mark.line + 1, e.msg);
  }
  if (!root.IsMap()) Fail("{}: expected a map of calibration fields at the top level (Kalibr or OpenCV)", path);
  if (root["cam0"] && root["cam0"].IsMap()) return LoadKalibr(path, root);
  return LoadOpenCvLayout(YamlFields(root), path);
}

}  // namespace

StereoCalibration LoadStereoCalibration(const std::string& path) {
  // The readers check what they use; this backstop turns whatever a parser still throws on a
  // malformed file into the one-line error naming the file.
  try {
    StereoCalibration c = LoadAnyFormat(path);
    ValidateStereoCalibration(c);
    return c;
  } catch (const cv::Exception& e) {
    std::string what = e.err;
    std::replace(what.begin(), what.end(), '\n', ' ');
    Fail("{}: cannot read the calibration (OpenCV: {})", path, what);
  } catch (const YAML::Exception& e) {
    Fail("{}: line {}: {}", path, e.mark.line + 1, e.msg);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail("{}: cannot read the calibration ({})", path, e.what());
  }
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
