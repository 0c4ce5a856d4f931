// What both translation units of the Python module share: checking numpy arrays at the boundary
// (dtype, shape, contiguity, rigid poses) and turning them into cv::Mat views or Eigen values,
// options from dicts or YAML files through the same OptionsReader the CLI uses, and results back
// out as numpy arrays that view the C++ buffers they came from.
#pragma once

#include <string>
#include <type_traits>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "confmap/core/camera.h"
#include "confmap/core/mesh.h"
#include "confmap/core/options.h"
#include "confmap/pipeline/presets.h"

namespace confmap::python {

namespace py = pybind11;

// A ValueError "<name>: <what>".
[[noreturn]] void ArgumentError(const std::string& name, const std::string& what);

// "a float64 array of shape (3, 4)", "a list", … for error messages.
std::string Describe(const py::handle& object);

// A C-contiguous numpy array of one dtype and 2 dimensions (or, with `colour`, H×W×3) as a cv::Mat
// header over its buffer: no copy, valid while `object` lives. rows/cols < 0 accept any size.
// ValueError naming `name` for anything else.
cv::Mat ImageView(const py::handle& object, const char* name, int cv_depth, bool colour, int rows, int cols);

// A transform as a new 4×4 float64 array.
py::array_t<double> PoseArray(const Transform& T);

// A 4×4 float64 rigid transform: R orthonormal (|RᵀR − I| ≤ 1e-4), det R > 0, last row 0 0 0 1.
Transform RigidPose(const py::handle& object, const char* name);

// N×3 points (float32 or float64, any strides; copied).
std::vector<Eigen::Vector3f> Points(const py::handle& object, const char* name,
                                    const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());
// A dict's 'origin': (x, y, z) finite metres (Mesh::origin).
Eigen::Vector3d OriginFrom(const py::handle& object, const std::string& name);

// A 1-D float array (float32 or float64; copied).
std::vector<float> Floats(const py::handle& object, const char* name);

// ValueError naming `name` and the first entry that is NaN or infinite: where a NaN would come
// back as a plausible number (a distance of max_distance) or poison a mean.
void RequireFinite(const std::vector<float>& values, const char* name);
void RequireFinite(const std::vector<Eigen::Vector3f>& points, const char* name);

// A str or os.PathLike as a path; ValueError naming `name` for anything else.
std::string PathOf(const py::object& object, const char* name);

// A PinholeCamera or a dict with exactly fx fy cx cy width height.
PinholeCamera CameraFrom(const py::handle& object, const char* name);

// A mesh dict (vertices N×3, optional triangles M×3 with indices < N) or a PLY path.
Mesh MeshFrom(const py::handle& object, const char* name);

// numpy views over C++ results: the arrays keep the moved data alive.
py::array MatView(const cv::Mat& mat);
py::dict MeshDict(Mesh mesh);
py::dict CloudDict(PointCloud cloud);
py::object JsonToPython(const nlohmann::json& json);

// A Python value as a YAML node, as a YAML file would have spelled it; `where` names it in errors.
YAML::Node ToYaml(const py::handle& object, const std::string& where);

// A dict of options, or a YAML file's path, as the YAML map it stands for; null for None (and an
// empty file). `name` is the argument, `where` comes back as what messages name (the file, or it).
YAML::Node OptionsYaml(const py::handle& object, const char* name, std::string& where);

// Fills `options` from None (left as they are), a dict (keys as in config.yaml; `name` prefixes
// errors) or a path to a YAML file. Unknown keys, wrong types and a `preset` (for options no
// preset sets) raise confmap.Error.
template <typename Options>
void ReadOptions(const py::handle& object, const char* name, Options& options) {
  std::string where;
  ReadOptionsYaml(OptionsYaml(object, name, where), where, options);
}

// Options by the shells' one rule (pipeline/presets.h): the dict's or file's `preset`, else
// realtime, applied to `target`, then its keys. Returns the preset applied.
template <typename Options, typename Target>
Preset ReadOptionsWithPreset(const py::handle& object, const char* name, Options& options, Target& target) {
  std::string where;
  const YAML::Node root = OptionsYaml(object, name, where);
  return LoadWithPreset(root, where, std::nullopt, options, target);
}

// Options as a dict with the keys and types of config.yaml (enums by name).
class DictWriter {
 public:
  explicit DictWriter(py::dict& out) : out_(out) {}
  template <typename T>
  void operator()(const char* key, T& value) {
    if constexpr (std::is_enum_v<T>) {
      out_[key] = EnumToString(value);
    } else if constexpr (std::is_same_v<T, float>) {
      out_[key] = std::stod(fmt::format("{}", value));  // 0.05, not 0.05000000074505806
    } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      out_[key] = value;
    } else {
      py::dict nested;
      DictWriter writer(nested);
      VisitFields(writer, value);
      out_[key] = nested;
    }
  }

 private:
  py::dict& out_;
};

template <typename Options>
py::dict OptionsDict(Options options) {
  py::dict out;
  DictWriter writer(out);
  VisitFields(writer, options);
  return out;
}

// The second translation unit: confmap.eval, confmap.simulate and PLY files.
void BindEvalAndSimulation(py::module_& m);
void BindJobs(py::module_& m);  // jobs.cc
void BindViewPlanner(py::module_& m);  // planner.cc

}  // namespace confmap::python
