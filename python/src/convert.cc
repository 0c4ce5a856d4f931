// The conversions at the Python boundary that every part of the extension uses (common.h): numpy
// arrays to images, poses, points and cameras, results to arrays and dicts, dicts and YAML files to
// options. Inputs are checked here, so that a wrong array raises ValueError naming the argument
// instead of reaching the C++ stages.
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

}  // namespace confmap::python
