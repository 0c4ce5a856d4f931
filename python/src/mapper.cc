// The Mapper's bindings (confmap.Mapper, confmap.PinholeCamera), the stereo stage on its own
// (confmap.stereo) and the default options (confmap.default_options).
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
#include "python/src/mapper.h"

namespace confmap::python {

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

namespace {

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

}  // namespace confmap::python
