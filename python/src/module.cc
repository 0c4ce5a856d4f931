// The `confmap._confmap` extension: the Mapper, the stereo stage and the camera, plus the array,
// option and result conversions both translation units use (common.h). Inputs are checked here,
// at the boundary, so that a wrong array raises ValueError instead of reaching the C++ stages.
#include <chrono>
#include <climits>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/esdf/esdf_query.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/pipeline/depth_input.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"
#include "confmap/plan/view_planner.h"
#include "confmap/stereo/calibration.h"
#include "confmap/sim/simulator.h"
#include "python/src/common.h"

namespace confmap::python {

// ---------------------------------------------------------------------------------------------
// Arrays in.

void ArgumentError(const std::string& name, const std::string& what) { throw py::value_error(name + ": " + what); }

namespace {

std::string Shape(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string DtypeName(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

py::array AsArray(const py::handle& object, const char* name) {
  if (!py::isinstance<py::array>(object)) ArgumentError(name, "expected a numpy array, got " + Describe(object));
  return py::reinterpret_borrow<py::array>(object);
}

const char* CvDepthName(int depth) { return depth == CV_8U ? "uint8" : depth == CV_32F ? "float32" : "float64"; }

bool DtypeIs(const py::array& a, int cv_depth) {
  switch (cv_depth) {
    case CV_8U: return a.dtype().is(py::dtype::of<uint8_t>());
    case CV_32F: return a.dtype().is(py::dtype::of<float>());
    default: return a.dtype().is(py::dtype::of<double>());
  }
}

}  // namespace

std::string Describe(const py::handle& object) {
  if (py::isinstance<py::array>(object)) {
    const auto a = py::reinterpret_borrow<py::array>(object);
    return "a " + DtypeName(a) + " array of shape " + Shape(a);
  }
  if (object.is_none()) return "None";
  return "a " + py::str(object.get_type().attr("__name__")).cast<std::string>();
}

std::string PathOf(const py::object& object, const char* name) {
  if (!(py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__")))
    ArgumentError(name, "expected a file path, got " + Describe(object));
  return py::str(py::module_::import("os").attr("fspath")(object)).cast<std::string>();
}

cv::Mat ImageView(const py::handle& object, const char* name, int cv_depth, bool colour, int rows, int cols) {
  const py::array a = AsArray(object, name);
  const std::string expected_shape = colour ? "H×W or H×W×3" : "H×W";
  if (!DtypeIs(a, cv_depth))
    ArgumentError(name, std::string("expected dtype ") + CvDepthName(cv_depth) + ", got " + Describe(a));
  if (!(a.ndim() == 2 || (colour && a.ndim() == 3 && a.shape(2) == 3)))
    ArgumentError(name, "expected a " + expected_shape + " array, got " + Describe(a));
  if (!(a.flags() & py::array::c_style))
    ArgumentError(name, "expected a C-contiguous array (np.ascontiguousarray makes one), got a strided view of shape " +
                            Shape(a));
  if (!(a.flags() & py::detail::npy_api::NPY_ARRAY_ALIGNED_))
    ArgumentError(name, "expected an aligned array (np.ascontiguousarray makes one), got an unaligned view");
  if (a.shape(0) == 0 || a.shape(1) == 0) ArgumentError(name, "the image is empty: " + Describe(a));
  if (a.shape(0) > INT_MAX || a.shape(1) > INT_MAX) ArgumentError(name, "the array is too large: " + Describe(a));
  if ((rows >= 0 && a.shape(0) != rows) || (cols >= 0 && a.shape(1) != cols))
    ArgumentError(name, "expected " + std::to_string(rows) + " rows and " + std::to_string(cols) +
                            " columns (the camera's height and width), got " + Describe(a));
  const int channels = a.ndim() == 3 ? 3 : 1;
  // The buffer is only read; cv::Mat has no const header.
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_MAKETYPE(cv_depth, channels),
                 const_cast<void*>(a.data()));
}

Transform RigidPose(const py::handle& object, const char* name) {
  const py::array a = AsArray(object, name);
  if (!DtypeIs(a, CV_64F)) ArgumentError(name, "expected a 4×4 float64 pose (T_world_cam), got " + Describe(a));
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    ArgumentError(name, "expected a 4×4 pose (T_world_cam), got " + Describe(a));
  const auto m = a.unchecked<double, 2>();
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      M(r, c) = m(r, c);
      if (!std::isfinite(M(r, c))) ArgumentError(name, "the pose holds a non-finite value");
    }
  if (std::abs(M(3, 0)) > 1e-9 || std::abs(M(3, 1)) > 1e-9 || std::abs(M(3, 2)) > 1e-9 || std::abs(M(3, 3) - 1) > 1e-9)
    ArgumentError(name, fmt::format("the last row of a rigid pose is 0 0 0 1, got {} {} {} {}", M(3, 0), M(3, 1),
                                    M(3, 2), M(3, 3)));
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4)
    ArgumentError(name, fmt::format("the rotation is not orthonormal (|RᵀR − I| = {:.3g}, at most 1e-4 allowed)", off));
  if (R.determinant() < 0) ArgumentError(name, "the rotation is a reflection (det R = −1), not a rigid pose");
  Transform T = Transform::Identity();
  T.linear() = R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

// World points as float, relative to `origin` (the shift taken in double).
std::vector<Eigen::Vector3f> Points(const py::handle& object, const char* name, const Eigen::Vector3d& origin) {
  const py::array a = AsArray(object, name);
  if (!(DtypeIs(a, CV_32F) || DtypeIs(a, CV_64F)))
    ArgumentError(name, "expected float32 or float64 points, got " + Describe(a));
  if (a.ndim() != 2 || a.shape(1) != 3) ArgumentError(name, "expected an N×3 array of points, got " + Describe(a));
  std::vector<Eigen::Vector3f> out(a.shape(0));
  if (DtypeIs(a, CV_32F)) {
    const auto p = a.unchecked<float, 2>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i)
      out[i] = (Eigen::Vector3d(p(i, 0), p(i, 1), p(i, 2)) - origin).cast<float>();
  } else {
    const auto p = a.unchecked<double, 2>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i)
      out[i] = (Eigen::Vector3d(p(i, 0), p(i, 1), p(i, 2)) - origin).cast<float>();
  }
  return out;
}

void RequireFinite(const std::vector<float>& values, const char* name) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) ArgumentError(name, fmt::format("entry {} is {}; expected finite values", i, values[i]));
}

void RequireFinite(const std::vector<Eigen::Vector3f>& points, const char* name) {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      ArgumentError(name, fmt::format("point {} is ({}, {}, {}); expected finite coordinates", i, points[i].x(),
                                      points[i].y(), points[i].z()));
}

std::vector<float> Floats(const py::handle& object, const char* name) {
  const py::array a = AsArray(object, name);
  if (!(DtypeIs(a, CV_32F) || DtypeIs(a, CV_64F))) ArgumentError(name, "expected float32 or float64 values, got " + Describe(a));
  if (a.ndim() != 1) ArgumentError(name, "expected a 1-D array, got " + Describe(a));
  std::vector<float> out(a.shape(0));
  if (DtypeIs(a, CV_32F)) {
    const auto v = a.unchecked<float, 1>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = v(i);
  } else {
    const auto v = a.unchecked<double, 1>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = static_cast<float>(v(i));
  }
  return out;
}

PinholeCamera CameraFrom(const py::handle& object, const char* name) {
  PinholeCamera camera;
  if (py::isinstance<PinholeCamera>(object)) {
    camera = object.cast<PinholeCamera>();
  } else if (py::isinstance<py::dict>(object)) {
    const auto d = py::reinterpret_borrow<py::dict>(object);
    for (const auto& [key, value] : d) {
      const std::string k = py::str(key).cast<std::string>();
      if (k != "fx" && k != "fy" && k != "cx" && k != "cy" && k != "width" && k != "height")
        ArgumentError(name, "unknown key '" + k + "' (a camera has fx fy cx cy width height)");
    }
    auto number = [&](const char* key) {
      if (!d.contains(key)) ArgumentError(name, std::string("missing '") + key + "' (a camera has fx fy cx cy width height)");
      try {
        return py::float_(d[key]).cast<double>();
      } catch (const py::error_already_set&) {
        ArgumentError(std::string(name) + "." + key, "expected a number, got " + Describe(d[key]));
      }
    };
    camera.fx = number("fx");
    camera.fy = number("fy");
    camera.cx = number("cx");
    camera.cy = number("cy");
    const double width = number("width"), height = number("height");
    if (width != std::floor(width) || height != std::floor(height) || !(width >= 1 && width <= (1 << 20)) ||
        !(height >= 1 && height <= (1 << 20)))
      ArgumentError(name, fmt::format("width and height must be whole positive pixel counts, got {} and {}", width, height));
    camera.width = static_cast<int>(width);
    camera.height = static_cast<int>(height);
  } else {
    ArgumentError(name, "expected a confmap.PinholeCamera or a dict fx fy cx cy width height, got " + Describe(object));
  }
  camera.Validate(name);
  return camera;
}

Eigen::Vector3d OriginFrom(const py::handle& object, const std::string& name) {
  Eigen::Vector3d o;
  try {
    const auto xyz = object.cast<std::tuple<double, double, double>>();
    o = {std::get<0>(xyz), std::get<1>(xyz), std::get<2>(xyz)};
  } catch (const py::cast_error&) {
    ArgumentError(name, "expected (x, y, z) in metres, got " + Describe(object));
  }
  if (!o.allFinite()) ArgumentError(name, fmt::format("expected finite coordinates, got ({}, {}, {})", o.x(), o.y(), o.z()));
  return o;
}

Mesh MeshFrom(const py::handle& object, const char* name) {
  if (py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__")) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(object)).cast<std::string>();
    py::gil_scoped_release release;
    return ReadPlyMesh(path);
  }
  if (!py::isinstance<py::dict>(object))
    ArgumentError(name, "expected a mesh dict (vertices, triangles) or a PLY path, got " + Describe(object));
  const auto d = py::reinterpret_borrow<py::dict>(object);
  if (!d.contains("vertices")) ArgumentError(name, "the mesh dict has no 'vertices'");
  Mesh mesh;
  mesh.vertices = Points(d["vertices"], (std::string(name) + "['vertices']").c_str());
  if (d.contains("origin")) mesh.origin = OriginFrom(d["origin"], std::string(name) + "['origin']");
  if (d.contains("triangles")) {
    const std::string where = std::string(name) + "['triangles']";
    const py::array t = AsArray(d["triangles"], where.c_str());
    if (t.ndim() != 2 || t.shape(1) != 3) ArgumentError(where, "expected an M×3 array of vertex indices, got " + Describe(t));
    if (!(t.dtype().kind() == 'i' || t.dtype().kind() == 'u'))
      ArgumentError(where, "expected integer vertex indices, got " + Describe(t));
    const py::array_t<int64_t, py::array::forcecast> indices(t);  // a copy unless already int64
    const auto idx = indices.unchecked<2>();
    for (py::ssize_t i = 0; i < t.shape(0); ++i) {
      Eigen::Vector3i tri;
      for (int k = 0; k < 3; ++k) {
        if (idx(i, k) < 0 || idx(i, k) >= static_cast<int64_t>(mesh.vertices.size()))
          ArgumentError(where, fmt::format("triangle {} has vertex index {}, outside [0, {})", i, idx(i, k),
                                           mesh.vertices.size()));
        tri[k] = static_cast<int>(idx(i, k));
      }
      mesh.triangles.push_back(tri);
    }
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Results out.

namespace {

template <typename T>
py::array VectorView(std::vector<T>& values, const std::vector<py::ssize_t>& shape, const py::handle& owner) {
  using Scalar = std::conditional_t<std::is_same_v<T, Eigen::Vector3f>, float,
                                    std::conditional_t<std::is_same_v<T, Eigen::Vector3i>, int, uint8_t>>;
  static_assert(sizeof(T) % sizeof(Scalar) == 0);
  return py::array(py::dtype::of<Scalar>(), shape, reinterpret_cast<Scalar*>(values.data()), owner);
}

py::array FloatView(std::vector<float>& values, const py::handle& owner) {
  return py::array(py::dtype::of<float>(), {static_cast<py::ssize_t>(values.size())}, values.data(), owner);
}

}  // namespace

py::array MatView(const cv::Mat& mat) {
  if (mat.empty()) return py::array(py::dtype::of<float>(), std::vector<py::ssize_t>{0, 0});
  const int depth = mat.depth();
  py::dtype dtype = depth == CV_8U    ? py::dtype::of<uint8_t>()
                    : depth == CV_32F ? py::dtype::of<float>()
                    : depth == CV_64F ? py::dtype::of<double>()
                    : depth == CV_16U ? py::dtype::of<uint16_t>()
                                      : py::dtype::of<int32_t>();
  if (!(depth == CV_8U || depth == CV_32F || depth == CV_64F || depth == CV_16U || depth == CV_32S))
    throw Error("internal: an image type without a numpy dtype");
  auto* held = new cv::Mat(mat);  // shares the pixels, keeps their reference count
  py::capsule owner(held, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape{mat.rows, mat.cols}, strides{static_cast<py::ssize_t>(mat.step[0]),
                                                               static_cast<py::ssize_t>(mat.elemSize())};
  if (mat.channels() > 1) {
    shape.push_back(mat.channels());
    strides.push_back(static_cast<py::ssize_t>(mat.elemSize1()));
  }
  return py::array(dtype, shape, strides, mat.data, owner);
}

py::dict MeshDict(Mesh mesh) {
  auto* held = new Mesh(std::move(mesh));
  py::capsule owner(held, [](void* p) { delete static_cast<Mesh*>(p); });
  const auto n = static_cast<py::ssize_t>(held->vertices.size());
  py::dict out;
  out["origin"] = py::make_tuple(held->origin.x(), held->origin.y(), held->origin.z());
  out["vertices"] = VectorView(held->vertices, {n, 3}, owner);
  out["triangles"] = VectorView(held->triangles, {static_cast<py::ssize_t>(held->triangles.size()), 3}, owner);
  if (!held->normals.empty()) out["normals"] = VectorView(held->normals, {n, 3}, owner);
  if (!held->colors.empty()) out["colors"] = VectorView(held->colors, {n, 3}, owner);
  if (!held->confidence.empty()) out["confidence"] = FloatView(held->confidence, owner);
  return out;
}

py::dict CloudDict(PointCloud cloud) {
  auto* held = new PointCloud(std::move(cloud));
  py::capsule owner(held, [](void* p) { delete static_cast<PointCloud*>(p); });
  const auto n = static_cast<py::ssize_t>(held->points.size());
  py::dict out;
  out["origin"] = py::make_tuple(held->origin.x(), held->origin.y(), held->origin.z());
  out["points"] = VectorView(held->points, {n, 3}, owner);
  if (!held->colors.empty()) out["colors"] = VectorView(held->colors, {n, 3}, owner);
  for (auto& property : held->properties) out[property.name.c_str()] = FloatView(property.values, owner);
  return out;
}

py::object JsonToPython(const nlohmann::json& json) {
  return py::module_::import("json").attr("loads")(json.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

// ---------------------------------------------------------------------------------------------
// Options in.

YAML::Node ToYaml(const py::handle& object, const std::string& where) {
  if (object.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::dict>(object)) {
    YAML::Node map(YAML::NodeType::Map);
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(object)) {
      if (!py::isinstance<py::str>(key)) Fail("{}: option names are strings, got {}", where, Describe(key));
      const std::string k = key.cast<std::string>();
      map[k] = ToYaml(value, where + "." + k);
    }
    return map;
  }
  if (py::isinstance<py::bool_>(object)) return YAML::Node(object.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::int_>(object) || py::isinstance<py::float_>(object))
    return YAML::Node(py::repr(object).cast<std::string>());  // Python's shortest round-trip spelling
  if (py::isinstance<py::str>(object)) return YAML::Node(object.cast<std::string>());
  if (py::hasattr(object, "__fspath__"))
    return YAML::Node(py::str(py::module_::import("os").attr("fspath")(object)).cast<std::string>());
  if (py::isinstance<py::array>(object) && py::reinterpret_borrow<py::array>(object).ndim() == 0)
    return ToYaml(object.attr("item")(), where);  // numpy scalars
  if (py::isinstance<py::list>(object) || py::isinstance<py::tuple>(object)) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const auto& item : object) list.push_back(ToYaml(item, where));
    return list;
  }
  // numpy scalar types (np.float32(0.1), np.int64(3)) are not arrays but have item().
  if (py::hasattr(object, "item") && py::hasattr(object, "dtype")) return ToYaml(object.attr("item")(), where);
  Fail("{}: cannot use {} as an option value", where, Describe(object));
}

YAML::Node OptionsYaml(const py::handle& object, const char* name, std::string& where) {
  where = name;
  if (object.is_none()) return YAML::Node();
  if (py::isinstance<py::dict>(object)) {
    const YAML::Node root = ToYaml(object, where);
    if (!root.IsMap()) Fail("{}: expected a map of options at the top level", where);
    return root;
  }
  if (py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__")) {
    where = py::str(py::module_::import("os").attr("fspath")(object)).cast<std::string>();
    return LoadConfigYaml(where);  // the checks of a --config file
  }
  ArgumentError(name, "expected a dict of options or a YAML file path, got " + Describe(object));
}

namespace {

// Mapper options from None, a dict or a YAML file: the `mapper` keys (stereo, tsdf, mesh, esdf,
// threads), or a whole `confmap run` config.yaml whose `mapper` section is taken. Either may name a
// `preset` at the top, applied before the other keys; none means realtime.
MapperOptions MapperOptionsFrom(const py::object& object) {
  std::string where;
  const YAML::Node root = OptionsYaml(object, "options", where);
  RunOptions run;
  run.mapper = MapperOptions();  // the Mapper's defaults, not a run's (which writes its mesh grey)
  Preset preset;
  if (root.IsMap() && root["mapper"] && !py::isinstance<py::dict>(object)) {
    preset = LoadWithPreset(root, where, std::nullopt, run, run.mapper);  // a run's config.yaml, checked whole
  } else {
    preset = LoadWithPreset(root, where, std::nullopt, run.mapper, run.mapper);
  }
  const MapperOptions& options = run.mapper;
  CheckPresetInputs(preset, options.stereo, "options.stereo.raft.weights");
  options.tsdf.Validate("options.tsdf");
  if (options.esdf.enabled) options.esdf.Validate("options.esdf");
  return options;
}

py::dict StatsDict(const MapperFrameStats& s, double total_ms) {
  py::dict d;
  d["rectify_ms"] = s.rectify_ms;
  d["stereo_ms"] = s.stereo_ms;
  d["confidence_ms"] = s.confidence_ms;
  d["depth_ms"] = s.depth_ms;
  d["integration_ms"] = s.integration_ms;
  d["total_ms"] = total_ms;
  d["pixels"] = s.pixels;
  d["matched"] = s.matched;
  d["kept"] = s.kept;
  d["voxels_updated"] = s.voxels_updated;
  return d;
}

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Colour images as numpy holds them: RGB unless `bgr` (OpenCV's order).
cv::Mat Grey(const cv::Mat& image, bool bgr) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, bgr ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY);
  return grey;
}

// (width, height) in pixels, or None: an empty size (the calibration's own).
cv::Size ImageSizeFrom(const py::object& object) {
  if (object.is_none()) return cv::Size();
  std::pair<int, int> wh;
  try {
    wh = object.cast<std::pair<int, int>>();
  } catch (const py::cast_error&) {
    ArgumentError("image_size", "expected (width, height) in pixels or None, got " + Describe(object));
  }
  if (wh.first <= 0 || wh.second <= 0)
    ArgumentError("image_size", fmt::format("must be positive pixels, got ({}, {})", wh.first, wh.second));
  return cv::Size(wh.first, wh.second);
}

// One Mapper and the lock that serialises calls on it from several Python threads (the GIL is
// released while it works, so two threads could otherwise reach the same map at once).
class PyMapper {
 public:
  PyMapper(const py::object& options, const py::object& camera, const py::object& baseline,
           const py::object& calibration, const py::object& image_size) {
    const MapperOptions o = MapperOptionsFrom(options);
    if (!calibration.is_none()) {
      if (!camera.is_none() || !baseline.is_none())
        ArgumentError("calibration", "give either a calibration file or camera and baseline, not both");
      mapper_ = std::make_unique<Mapper>(o, LoadStereoCalibration(PathOf(calibration, "calibration")),
                                         ImageSizeFrom(image_size));
      return;
    }
    if (camera.is_none()) ArgumentError("camera", "give a camera (and a baseline for stereo) or a calibration file");
    const PinholeCamera cam = CameraFrom(camera, "camera");
    if (baseline.is_none()) {
      mapper_ = std::make_unique<Mapper>(o, cam);
      return;
    }
    double b = 0;
    try {
      b = py::float_(baseline).cast<double>();
    } catch (const py::error_already_set&) {
      ArgumentError("baseline", "expected a number of metres or None, got " + Describe(baseline));
    }
    if (!(std::isfinite(b) && b > 0)) ArgumentError("baseline", fmt::format("must be positive metres, got {}", b));
    mapper_ = std::make_unique<Mapper>(o, StereoRig::Rectified(cam, b));
  }

  py::dict Integrate(const py::object& left, const py::object& right, const py::object& pose, bool bgr) {
    if (!mapper_->rig()) Fail("Mapper: built for depth input (no baseline); use integrate_depth or give a baseline");
    const cv::Size size = mapper_->rig()->size();
    const cv::Mat l = ImageView(left, "left", CV_8U, true, size.height, size.width);
    const cv::Mat r = ImageView(right, "right", CV_8U, true, size.height, size.width);
    const Transform T = RigidPose(pose, "T_world_cam");
    MapperFrameStats stats;
    double total_ms = 0;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      const auto start = std::chrono::steady_clock::now();
      stats = mapper_->Integrate(Grey(l, bgr), Grey(r, bgr), T);
      total_ms = MsSince(start);
      Record(stats, total_ms);
    }
    return StatsDict(stats, total_ms);
  }

  py::dict IntegrateDepth(const py::object& depth, const py::object& pose, const py::object& confidence,
                          const py::object& intensity) {
    const PinholeCamera& cam = mapper_->camera();
    DepthFrame frame;
    frame.depth = ImageView(depth, "depth", CV_32F, false, cam.height, cam.width);
    DepthInputCounts counts;
    if (!confidence.is_none()) {
      // As a bag's confidence: clamped to [0, 1] and counted, NaN taken as 0 (depth_input.h), so a
      // confidence of 5 cannot weigh a pixel five times.
      frame.confidence = ConfidenceToUnit(ImageView(confidence, "confidence", CV_32F, false, cam.height, cam.width),
                                          ConfidenceConvention::kUnit, "confidence", counts);
    }
    if (!intensity.is_none()) frame.intensity = ImageView(intensity, "intensity", CV_8U, false, cam.height, cam.width);
    const Transform T = RigidPose(pose, "T_world_cam");
    MapperFrameStats stats;
    double total_ms = 0;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      const auto start = std::chrono::steady_clock::now();
      stats = mapper_->IntegrateDepth(frame, T);
      total_ms = MsSince(start);
      Record(stats, total_ms);
    }
    py::dict out = StatsDict(stats, total_ms);
    out["out_of_range_confidence"] = counts.out_of_range_confidence;
    out["invalid_confidence"] = counts.invalid_confidence_pixels;
    return out;
  }

  void Save(const std::string& path) {
    const auto frames = static_cast<int64_t>(Frames());
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    mapper_->SaveMap(path, frames, 0.0);
  }

  py::dict Load(const std::string& path) {
    MapFileInfo info;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      info = mapper_->LoadMap(path);
    }
    py::dict out;
    out["frames"] = info.frames;
    out["origin"] = py::make_tuple(info.origin.x, info.origin.y, info.origin.z);
    out["blocks"] = mapper_->tsdf().size();
    return out;
  }

  double UpdateEsdf(bool full) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    return full ? mapper_->RebuildEsdf() : mapper_->UpdateEsdf();
  }

  py::dict ExtractMesh(const py::object& overrides) {
    MeshOptions options = mapper_->options().mesh;
    ReadOptions(overrides, "options", options);
    Mesh mesh;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      mesh = mapper_->ExtractMesh(options);
    }
    return MeshDict(std::move(mesh));
  }

  py::dict SurfaceVoxels(const py::object& overrides) {
    MeshOptions options = mapper_->options().mesh;
    ReadOptions(overrides, "options", options);
    PointCloud cloud;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      cloud = mapper_->SurfaceVoxels(options);
    }
    return CloudDict(std::move(cloud));
  }

  // Samples of the ESDF at the points, in their order.
  std::vector<EsdfSample> Query(const py::object& points) {
    if (!mapper_->options().esdf.enabled)
      Fail("options.esdf.enabled: the ESDF is off; create the Mapper with {{'esdf': {{'enabled': True}}}}");
    const std::vector<Eigen::Vector3f> p = Points(points, "points", mapper_->origin().vector());
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    return QueryEsdf(mapper_->esdf(), &mapper_->tsdf(), p, mapper_->options().esdf.threads);
  }

  py::dict LastStereo() {
    if (!mapper_->rig()) Fail("Mapper: a depth mapper has no stereo output");
    std::lock_guard<std::mutex> lock(mutex_);
    const StereoFrame& s = mapper_->last_stereo();
    py::dict out;
    out["disparity"] = MatView(s.disparity.clone());
    out["confidence"] = MatView(s.confidence.clone());
    out["depth"] = MatView(s.depth.clone());
    return out;
  }

  py::object Stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (history_.empty()) return py::none();
    return StatsDict(history_.back().first, history_.back().second);
  }
  py::list History() {
    std::lock_guard<std::mutex> lock(mutex_);
    py::list out;
    for (const auto& [s, ms] : history_) out.append(StatsDict(s, ms));
    return out;
  }
  std::size_t Frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return history_.size();
  }
  std::size_t Blocks() {
    std::lock_guard<std::mutex> lock(mutex_);
    return mapper_->tsdf().size();
  }
  const Mapper& mapper() const { return *mapper_; }
  // Runs f(mapper) under the Mapper's lock, without the GIL (f must not touch Python objects).
  template <class F>
  void Locked(F&& f) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    f(*mapper_);
  }
  py::object baseline() const {
    return mapper_->rig() ? py::object(py::float_(mapper_->rig()->baseline())) : py::object(py::none());
  }

 private:
  void Record(const MapperFrameStats& s, double total_ms) { history_.emplace_back(s, total_ms); }

  std::unique_ptr<Mapper> mapper_;
  std::mutex mutex_;
  std::vector<std::pair<MapperFrameStats, double>> history_;
};

py::dict Stereo(const py::object& left, const py::object& right, const py::object& camera, double baseline,
                const py::object& options, bool bgr) {
  StereoOptions o;
  const Preset preset = ReadOptionsWithPreset(options, "options", o, o);
  CheckPresetInputs(preset, o, "options.raft.weights");
  const PinholeCamera cam = CameraFrom(camera, "camera");
  if (!(std::isfinite(baseline) && baseline > 0)) ArgumentError("baseline", fmt::format("must be positive metres, got {}", baseline));
  const cv::Mat l = ImageView(left, "left", CV_8U, true, cam.height, cam.width);
  const cv::Mat r = ImageView(right, "right", CV_8U, true, cam.height, cam.width);
  StereoFrame s;
  {
    py::gil_scoped_release release;
    StereoDepth stereo(o);
    s = stereo.Compute(Grey(l, bgr), Grey(r, bgr), cam.fx, baseline);
  }
  py::dict out;
  out["disparity"] = MatView(s.disparity);
  out["confidence"] = MatView(s.confidence);
  out["depth"] = MatView(s.depth);
  out["matcher_ms"] = s.matcher_ms;
  out["features_ms"] = s.features_ms;
  out["confidence_ms"] = s.confidence_ms;
  out["depth_ms"] = s.depth_ms;
  return out;
}

py::dict DefaultOptions(const std::string& kind, const std::string& preset_name) {
  const Preset preset = EnumFromString<Preset>(preset_name, "preset");
  if (kind == "mapper" || kind == "stereo" || kind == "run") {
    RunOptions run;
    LoadWithPreset(YAML::Node(), "", preset, run, run.mapper);
    py::dict out = kind == "mapper" ? OptionsDict(run.mapper) : kind == "stereo" ? OptionsDict(run.mapper.stereo) : OptionsDict(run);
    out["preset"] = preset_name;
    return out;
  }
  if (preset != kDefaultPreset) ArgumentError("preset", "only mapper, stereo and run take a preset, not " + kind);
  if (kind == "mesh") return OptionsDict(MeshOptions());
  if (kind == "simulate") return OptionsDict(sim::SimulatorOptions());
  ArgumentError("kind", "expected one of mapper, stereo, mesh, simulate, run; got '" + kind + "'");
}

constexpr const char* kPointsDoc = "points: N×3 float32 or float64 world points (copied).";

}  // namespace

}  // namespace confmap::python

namespace confmap::python {
namespace {

void BindCamera(py::module_& m) {
  py::class_<PinholeCamera>(m, "PinholeCamera", "Pinhole intrinsics of a rectified image (pixels).")
      .def(py::init([](double fx, double fy, double cx, double cy, int width, int height) {
             PinholeCamera c{fx, fy, cx, cy, width, height};
             c.Validate("PinholeCamera");
             return c;
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("width"), py::arg("height"),
           "A camera with focal lengths fx, fy and principal point cx, cy in pixels, and its image size.")
      .def_readwrite("fx", &PinholeCamera::fx, "Focal length along x, pixels.")
      .def_readwrite("fy", &PinholeCamera::fy, "Focal length along y, pixels.")
      .def_readwrite("cx", &PinholeCamera::cx, "Principal point x, pixels.")
      .def_readwrite("cy", &PinholeCamera::cy, "Principal point y, pixels.")
      .def_readwrite("width", &PinholeCamera::width, "Image width, pixels.")
      .def_readwrite("height", &PinholeCamera::height, "Image height, pixels.")
      .def("to_dict",
           [](const PinholeCamera& c) {
             return py::dict(py::arg("fx") = c.fx, py::arg("fy") = c.fy, py::arg("cx") = c.cx, py::arg("cy") = c.cy,
                             py::arg("width") = c.width, py::arg("height") = c.height);
           },
           "The camera as a dict fx fy cx cy width height.")
      .def("__repr__", [](const PinholeCamera& c) {
        return fmt::format("PinholeCamera(fx={}, fy={}, cx={}, cy={}, width={}, height={})", c.fx, c.fy, c.cx, c.cy,
                           c.width, c.height);
      });
}

// The Mapper: its construction and the frames it fuses; returns the class for the other parts.
py::class_<PyMapper> BindMapperInput(py::module_& m) {
  py::class_<PyMapper> mapper(m, "Mapper", R"doc(
A confidence-aware TSDF map built from stereo pairs (or depth) and camera poses.

options: None (the defaults of `confmap run`), a dict with the keys of the `mapper` section of
  `confmap run`'s config.yaml (stereo, tsdf, mesh, esdf, threads; nested dicts, unknown keys
  rejected as in YAML), or the path of such a YAML file (a whole config.yaml also works: its
  `mapper` section is used). confmap.default_options("mapper") lists every key. A top-level
  "preset" (realtime, the default; quality; paper) is applied before the other keys.
camera: a confmap.PinholeCamera or a dict fx fy cx cy width height (the rectified left camera).
baseline: the stereo baseline in metres; None makes a depth mapper (integrate_depth only).
calibration: instead of camera and baseline, a Kalibr camchain or OpenCV stereo calibration file;
  integrate then takes the raw pairs and rectifies them (the `rectify` options), and poses are
  those of the raw left camera (cam0). image_size: (width, height) of the raw images when the
  file does not state it.

Calls on one Mapper from several threads are serialised; separate Mappers run in parallel (the
GIL is released while they work).)doc");
  mapper.def(py::init<const py::object&, const py::object&, const py::object&, const py::object&, const py::object&>(),
           py::arg("options"), py::arg("camera") = py::none(), py::arg("baseline") = py::none(), py::kw_only(),
           py::arg("calibration") = py::none(), py::arg("image_size") = py::none(),
           "A Mapper from options (dict, YAML path or None) and a camera with, for stereo, the baseline in metres, "
           "or a calibration file.")
      .def("integrate", &PyMapper::Integrate, py::arg("left"), py::arg("right"), py::arg("T_world_cam"),
           py::arg("bgr") = false, R"doc(
Fuses one stereo pair seen from T_world_cam: rectified for a Mapper of camera and baseline, raw
for a Mapper of a calibration (rectified here).

left, right: uint8 arrays H×W (grey, used in place without a copy) or H×W×3 (converted to grey,
  a copy; RGB order unless bgr=True), C-contiguous, of the camera's (or calibration's) size.
T_world_cam: 4×4 float64 rigid transform from the left camera (raw cam0 for a calibration) to
  the world (x right, y down, z forward in the camera).
Returns the frame's stats: stage times in ms (stereo, confidence, depth, integration, total) and
pixel counts (pixels, matched, kept, voxels_updated).)doc")
      .def("integrate_depth", &PyMapper::IntegrateDepth, py::arg("depth"), py::arg("T_world_cam"),
           py::arg("confidence") = py::none(), py::arg("intensity") = py::none(), R"doc(
Fuses a depth image from any source (a depth camera, your own network) seen from T_world_cam.

depth: float32 H×W metres along the optical axis; 0 or NaN = no depth.
confidence: float32 H×W in [0, 1] (NaN = none), the per-pixel confidence that sets the TSDF
  weight under the confidence weightings; None = 1 everywhere.
intensity: uint8 H×W grey values for the mesh colours, or None.
All arrays are C-contiguous, of the camera's size, and used in place (no copy).
Returns the frame's stats, as integrate does.)doc");
  return mapper;
}

// The map out: meshes, voxels, map files and the ESDF's updates.
void BindMapperOutputs(py::class_<PyMapper>& mapper) {
  mapper
      .def("mesh", &PyMapper::ExtractMesh, py::arg("options") = py::none(), R"doc(
The marching-cubes mesh of the map as a dict of numpy arrays: vertices N×3 float32 (metres,
relative to origin, the (x, y, z) Mapper.origin also in the dict), triangles M×3 int32, normals N×3 float32, colors N×3 uint8, confidence N float32.
The arrays view the extracted mesh (no copy after extraction).
options: a dict overriding the Mapper's mesh options for this call (min_weight, min_confidence,
  color grey|intensity|confidence, confidence_min, confidence_max, threads).)doc")
      .def("surface_voxels", &PyMapper::SurfaceVoxels, py::arg("options") = py::none(), R"doc(
Voxels on the surface (|distance| < half a voxel) that pass the mesh thresholds, as a dict of
numpy arrays: points N×3 float32 (voxel centres, relative to origin), colors N×3 uint8 (VIBGYOR by confidence),
confidence (as mesh.voxel_confidence reports it), weight, distance, distance_std (the spread of
the frames' signed distances, metres; NaN for voxels from a format-1 map file) and observations
(frames fused) N float32, and origin (x, y, z) as Mapper.origin. options: as for mesh().)doc")
      .def("update_esdf", [](PyMapper& self) { return self.UpdateEsdf(false); }, R"doc(
Brings the ESDF up to date with the TSDF blocks changed since the last call (incremental) and
returns the milliseconds it took. Needs options {'esdf': {'enabled': True}}; queries see the ESDF
as of the last update.)doc")
      .def("save", &PyMapper::Save, py::arg("path"), R"doc(
Writes the map (TSDF with confidence, the ESDF when enabled, the options) as a map file (.cmap,
docs/map_format.md): temporary name, fsync, rename. `confmap mesh`, `info`, `merge` and
`run --resume` read it.)doc")
      .def("load", &PyMapper::Load, py::arg("path"), R"doc(
Replaces this Mapper's map with the one in a map file and returns {'frames', 'blocks', 'origin'}. The file's
voxel size and block size must be this Mapper's; a corrupt or truncated file raises confmap.Error
naming the file and block.)doc")
      .def("rebuild_esdf", [](PyMapper& self) { return self.UpdateEsdf(true); },
           "Recomputes the whole ESDF in one batch; returns the milliseconds it took.");
}

// The ESDF at points, for planners.
void BindMapperEsdfQueries(py::class_<PyMapper>& mapper) {
  mapper
      .def("esdf_distance",
           [](PyMapper& self, const py::object& points) {
             const auto samples = self.Query(points);
             py::array_t<float> out(static_cast<py::ssize_t>(samples.size()));
             auto o = out.mutable_unchecked<1>();
             for (std::size_t i = 0; i < samples.size(); ++i) o(i) = samples[i].distance;
             return out;
           },
           py::arg("points"),
           (std::string("ESDF distance (metres, negative inside obstacles, ±esdf.max_distance beyond any surface) "
                        "at each point, trilinear between observed voxel centres; N float32, meaningless where "
                        "observed() is False. ") + kPointsDoc).c_str())
      .def("esdf_gradient",
           [](PyMapper& self, const py::object& points) {
             const auto samples = self.Query(points);
             py::array_t<float> out({static_cast<py::ssize_t>(samples.size()), py::ssize_t{3}});
             auto o = out.mutable_unchecked<2>();
             for (std::size_t i = 0; i < samples.size(); ++i)
               for (int k = 0; k < 3; ++k) o(i, k) = samples[i].gradient[k];
             return out;
           },
           py::arg("points"),
           (std::string("ESDF gradient (pointing away from the nearest surface) at each point; N×3 float32. ") +
            kPointsDoc).c_str())
      .def("observed",
           [](PyMapper& self, const py::object& points) {
             const auto samples = self.Query(points);
             py::array_t<bool> out(static_cast<py::ssize_t>(samples.size()));
             auto o = out.mutable_unchecked<1>();
             for (std::size_t i = 0; i < samples.size(); ++i) o(i) = samples[i].observed;
             return out;
           },
           py::arg("points"),
           (std::string("Whether the ESDF has observed each point (False: unknown space); N bool. ") + kPointsDoc).c_str())
      .def("esdf_query",
           [](PyMapper& self, const py::object& points) {
             const auto samples = self.Query(points);
             const auto n = static_cast<py::ssize_t>(samples.size());
             py::array_t<float> distance(n), confidence(n), gradient({n, py::ssize_t{3}});
             py::array_t<bool> observed(n);
             auto d = distance.mutable_unchecked<1>();
             auto c = confidence.mutable_unchecked<1>();
             auto g = gradient.mutable_unchecked<2>();
             auto o = observed.mutable_unchecked<1>();
             for (py::ssize_t i = 0; i < n; ++i) {
               d(i) = samples[i].distance;
               c(i) = samples[i].confidence;
               o(i) = samples[i].observed;
               for (int k = 0; k < 3; ++k) g(i, k) = samples[i].gradient[k];
             }
             return py::dict(py::arg("distance") = distance, py::arg("gradient") = gradient,
                             py::arg("observed") = observed, py::arg("confidence") = confidence);
           },
           py::arg("points"),
           (std::string("distance, gradient, observed and confidence (of the nearest surface voxel, NaN if none) "
                        "at each point in one pass, as a dict. ") + kPointsDoc).c_str());
}

// The last frame, the history and the effective options.
void BindMapperState(py::class_<PyMapper>& mapper) {
  mapper
      .def("last_stereo", &PyMapper::LastStereo,
           "Disparity (pixels), confidence and depth (metres) of the last stereo frame as float32 H×W arrays "
           "(NaN where there is none); copies.")
      .def_property_readonly("stats", &PyMapper::Stats,
                             "The last frame's stats (stage times in ms and pixel counts) as a dict; None before any frame.")
      .def_property_readonly("history", &PyMapper::History, "Every frame's stats, in order, as a list of dicts.")
      .def_property_readonly("frames", &PyMapper::Frames, "Frames fused so far.")
      .def_property_readonly("blocks", &PyMapper::Blocks, "Allocated TSDF blocks.")
      .def_property_readonly(
          "origin",
          [](const PyMapper& self) {
            const MapOrigin& o = self.mapper().origin();
            return py::make_tuple(o.x, o.y, o.z);
          },
          "World position (x, y, z), metres, of the map's (0, 0, 0): mesh vertices and voxel points are "
          "relative to it (zero unless the first camera lay over 1 km from the world origin, or options "
          "origin set it); ESDF queries take world points.")
      .def_property_readonly("camera", [](const PyMapper& self) { return self.mapper().camera(); }, "The camera.")
      .def_property_readonly("baseline", &PyMapper::baseline, "Stereo baseline in metres; None for a depth mapper.")
      .def_property_readonly("options", [](const PyMapper& self) { return OptionsDict(self.mapper().options()); },
                             "The effective options (after the Mapper's own adjustments) as a dict.");
}

void BindStereoAndOptions(py::module_& m) {
  m.def("stereo", &Stereo, py::arg("left"), py::arg("right"), py::arg("camera"), py::arg("baseline"),
        py::arg("options") = py::none(), py::arg("bgr") = false, R"doc(
Runs the stereo stage on one rectified pair: matcher, confidence and depth.

left, right: uint8 H×W or H×W×3 arrays as for Mapper.integrate. camera: PinholeCamera or dict
(its fx and size are used). baseline: metres. options: a dict with the keys of the `stereo`
section (matcher, sgbm, features, confidence, depth, threads; "preset" first, as for Mapper) or
a YAML file of them.
Returns a dict: disparity (pixels), confidence ([0, 1]) and depth (metres), float32 H×W with NaN
where there is none (views, no copy), and the stage times in ms.)doc");

  m.def("default_options", &DefaultOptions, py::arg("kind") = "mapper", py::arg("preset") = "realtime", R"doc(
The default options of `kind` as a dict with the keys of config.yaml: "mapper" (Mapper), "stereo"
(confmap.stereo), "mesh" (Mapper.mesh overrides), "simulate" (confmap.simulate) or "run" (the
whole `confmap run` config). For mapper, stereo and run, `preset` (realtime, quality or paper)
gives the values that preset sets, and the dict names it under "preset".)doc");
}

}  // namespace
}  // namespace confmap::python

namespace confmap::python {

py::array_t<double> PoseArray(const Transform& T) {
  py::array_t<double> out({4, 4});
  auto o = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o(r, c) = T.matrix()(r, c);
  return out;
}

namespace {

py::dict ViewScoreDict(const ViewScore& s) {
  py::dict out;
  out["T_world_cam"] = PoseArray(s.T_world_cam);
  out["frontier"] = s.frontier;
  out["confidence_gain"] = s.confidence_gain;
  out["path_cost"] = s.path_cost;
  out["utility"] = s.utility;
  return out;
}

// confmap.ViewPlanner: the next view on a Mapper's map (plan/view_planner.h), as `confmap explore`
// plans each of its decisions: the ESDF brought up to date, the confidence model fitted to the map.
class PyViewPlanner {
 public:
  PyViewPlanner(py::object mapper, const py::object& options) : mapper_(std::move(mapper)) {
    ReadOptions(options, "options", options_);
    options_.Validate("options");
    viewed_ = ViewedSpace(options_.viewed);
  }

  // Marks what a view flown from T_world_cam looked through (plan/viewed_space.h), in the map's frame.
  void RecordView(const py::object& T_world_cam) {
    const Transform T = RigidPose(T_world_cam, "T_world_cam");
    mapper_.cast<PyMapper&>().Locked([&](Mapper& mapper) {
      Transform T_map_cam = T;
      T_map_cam.translation() -= mapper.origin().vector();
      viewed_.AddView(mapper.camera(), T_map_cam, mapper.tsdf(), options_.min_weight);
      model_.Observe(mapper.last_stereo().depth, mapper.last_stereo().confidence, mapper.camera());
    });
  }

  py::dict Next(const py::object& position, int decision_index) {
    py::array_t<double> xyz(position);
    if (xyz.size() != 3)  // reshape's own error would name no argument
      Fail("position: expected 3 numbers (x, y, z in metres), got an array of shape ({})", [&] {
        std::string shape;
        for (py::ssize_t d = 0; d < xyz.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(xyz.shape(d));
        return shape;
      }());
    const std::vector<Eigen::Vector3f> from = Points(xyz.reshape({1, 3}), "position");
    RequireFinite(from, "position");
    ViewDecision decision;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    float best = 0;
    double pixels = 0;
    mapper_.cast<PyMapper&>().Locked([&](Mapper& mapper) {
      if (!mapper.options().esdf.enabled)
        Fail("ViewPlanner: the Mapper keeps no ESDF to plan in; make it with options {{'esdf': {{'enabled': True}}}}");
      mapper.UpdateEsdf();
      origin = mapper.origin().vector();
      StereoConfidenceModel model = model_;
      model.FitBest(mapper.tsdf(), options_.min_weight);
      best = model.best;
      pixels = model.pixels();
      const ViewPlanner planner(mapper.tsdf(), mapper.esdf(), mapper.camera(), options_, model, &viewed_);
      decision = planner.Next(from[0] - origin.cast<float>(), decision_index);
    });
    // Back to the world: the planner works in the map's frame (Mapper::origin).
    auto to_world = [&](ViewScore s) {
      s.T_world_cam.translation() += origin;
      return s;
    };
    py::dict out;
    out["found"] = decision.found;
    out["model_best"] = best;
    out["model_pixels"] = pixels;
    py::list candidates;
    for (const ViewScore& c : decision.candidates) candidates.append(ViewScoreDict(to_world(c)));
    out["candidates"] = candidates;
    if (!decision.found) return out;
    out.attr("update")(ViewScoreDict(to_world(decision.chosen)));
    py::array_t<double> path({static_cast<py::ssize_t>(decision.path.points.size()), py::ssize_t{3}});
    auto p = path.mutable_unchecked<2>();
    for (std::size_t i = 0; i < decision.path.points.size(); ++i)
      for (int k = 0; k < 3; ++k) p(i, k) = decision.path.points[i][k] + origin[k];
    out["path"] = path;
    out["path_length"] = decision.path.length;
    out["min_clearance"] = decision.path.min_clearance;
    return out;
  }

 private:
  py::object mapper_;  // keeps the Mapper alive
  ViewPlannerOptions options_;
  ViewedSpace viewed_;  // the views recorded with record_view
  StereoConfidenceModel model_;  // learnt from the stereo frames recorded with record_view
};

void BindViewPlanner(py::module_& m) {
  py::class_<PyViewPlanner>(m, "ViewPlanner", R"doc(
Where to look next on a Mapper's map (docs/planner.md): candidate camera poses in free space
within options.sample_radius of a position, each scored by the unobserved space its view reaches
(frontier) and the low-confidence surface it would see better (confidence_gain), less the way
there, as `confmap explore` plans. The Mapper must keep an ESDF (options {'esdf': {'enabled': True}}).)doc")
      .def(py::init<py::object, const py::object&>(), py::arg("mapper"), py::arg("options") = py::none(),
           "mapper: a confmap.Mapper; options: None, a dict or a YAML file of the `planner` keys of `confmap explore`'s "
           "config.yaml (confidence_weight 0 is the frontier planner).")
      .def("next", &PyViewPlanner::Next, py::arg("position"), py::arg("decision_index") = 0,
           R"doc(The next view from `position` (3 world metres): a dict with found; where found, T_world_cam
(4×4), frontier, confidence_gain, path_cost, utility, path (N×3 world points from position to the
view, every segment checked clear of the map's obstacles), path_length and min_clearance (metres);
candidates (every scored candidate, best first, with the same keys), model_best (the best
confidence the map holds, the model's prior) and model_pixels (the pixels of the recorded stereo
frames the model learnt its range and incidence response from). decision_index varies the candidates reproducibly.)doc")
      .def("record_view", &PyViewPlanner::RecordView, py::arg("T_world_cam"),
           R"doc(Records that a view was flown from T_world_cam (4×4, after the Mapper fused its frame): the space
it looked through, up to options.viewed.range and the map's surfaces, is no frontier to later
decisions, though open water leaves it unobserved in the map; and the confidence the Mapper's last
stereo frame got at each range and incidence teaches the planner's confidence model (a depth
Mapper's frames teach it nothing: the prior stays). Record every frame flown, as `confmap explore`
and confmap_node do; without records every unobserved voxel counts as unseen.)doc");
}

}  // namespace
}  // namespace confmap::python

PYBIND11_MODULE(_confmap, m) {
  using namespace confmap::python;
  m.doc() = "Confidence-aware TSDF mapping from stereo: the compiled part of the confmap package.";
  py::register_exception<confmap::Error>(m, "Error", PyExc_ValueError);
  BindCamera(m);
  py::class_<PyMapper> mapper = BindMapperInput(m);
  BindMapperOutputs(mapper);
  BindMapperEsdfQueries(mapper);
  BindMapperState(mapper);
  BindStereoAndOptions(m);
  BindEvalAndSimulation(m);
  BindJobs(m);
  BindViewPlanner(m);
}
