// The second translation unit of the extension: the evaluation functions behind confmap.eval
// (the same code and JSON keys as `confmap eval-stereo` and `confmap eval-mesh`), the simulator
// behind confmap.simulate, and PLY files.
#include <memory>
#include <string>
#include <utility>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/eval/sparsification.h"
#include "confmap/eval/stereo_metrics.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/stereo_evaluation.h"
#include "confmap/sim/dataset.h"
#include "confmap/sim/simulator.h"
#include "python/src/common.h"

namespace confmap::python {
namespace {

py::array_t<double> DoubleArray(const std::vector<double>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

py::array_t<float> FloatArray(const std::vector<float>& values) {
  py::array_t<float> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

py::dict SparsificationDict(const Sparsification& s) {
  std::vector<double> fractions(s.curve.size());
  for (std::size_t i = 0; i < fractions.size(); ++i) fractions[i] = (i + 1.0) / fractions.size();
  return py::dict(py::arg("fractions") = DoubleArray(fractions), py::arg("curve") = DoubleArray(s.curve),
                  py::arg("auc") = s.auc, py::arg("auc_optimal") = s.auc_optimal, py::arg("auc_random") = s.auc_random);
}

void SameLength(const std::vector<float>& a, const std::vector<float>& b, const char* name_a, const char* name_b) {
  if (a.size() != b.size())
    ArgumentError(name_b, fmt::format("expected as many values as {} ({}), got {}", name_a, a.size(), b.size()));
}

py::dict StereoMetricsDict(const StereoMetrics& m) {
  py::dict d;
  d["epe"] = m.epe;
  d["bad2"] = m.bad2;
  d["bad3"] = m.bad3;
  d["bad4"] = m.bad4;
  d["bad2_est"] = m.bad2_est;
  d["bad3_est"] = m.bad3_est;
  d["density"] = m.density;
  d["auc"] = m.auc;
  d["auc_optimal"] = m.auc_optimal;
  d["auc_random"] = m.auc_random;
  d["auc_bad3"] = m.auc_bad3;
  d["auc_bad3_optimal"] = m.auc_bad3_optimal;
  d["auc_bad3_random"] = m.auc_bad3_random;
  d["gt_pixels"] = m.gt_pixels;
  d["estimated_pixels"] = m.estimated_pixels;
  return d;
}

// The simulator as a Python sequence of frames.
class PySimulation {
 public:
  explicit PySimulation(const py::object& options) {
    ReadOptions(options, "options", options_);
    py::gil_scoped_release release;
    sim_ = sim::MakeSimulation(options_);
  }

  std::size_t size() const { return sim_.poses.size(); }

  py::dict Frame(py::ssize_t k) const {
    const auto n = static_cast<py::ssize_t>(size());
    if (k < 0) k += n;
    if (k < 0 || k >= n) throw py::index_error(fmt::format("frame {} of a {}-frame simulation", k, n));
    sim::StereoFrame f;
    {
      py::gil_scoped_release release;
      f = sim_.Render(static_cast<std::size_t>(k));
    }
    const sim::TrajectoryPose& pose = sim_.poses[k];
    const py::array_t<double> T = PoseArray(pose.T_world_cam);
    py::dict out;
    out["index"] = k;
    out["stamp_ns"] = pose.stamp_ns;
    out["time"] = 1e-9 * static_cast<double>(pose.stamp_ns);
    out["left"] = MatView(f.left);
    out["right"] = MatView(f.right);
    out["depth"] = MatView(f.depth);
    out["regions"] = MatView(f.regions);
    out["T_world_cam"] = T;
    return out;
  }

  py::dict GroundTruthMesh(double resolution) const {
    if (!(resolution >= 0.005 && resolution <= 10))
      ArgumentError("resolution", fmt::format("expected 0.005 to 10 metres, got {}", resolution));
    Mesh mesh;
    {
      py::gil_scoped_release release;
      mesh = sim::WorldMesh(sim_.world, resolution);
    }
    return MeshDict(std::move(mesh));
  }

  const sim::Simulation& sim() const { return sim_; }
  const sim::SimulatorOptions& options() const { return options_; }

 private:
  sim::SimulatorOptions options_;
  sim::Simulation sim_;
};

// A point dict (points, optional colors and float properties) as a PointCloud.
PointCloud CloudFromDict(const py::dict& data) {
  PointCloud cloud;
  cloud.points = Points(data["points"], "data['points']");
  const std::size_t n = cloud.points.size();
  for (const auto& [key, value] : data) {
    const std::string k = py::str(key).cast<std::string>();
    if (k == "points") continue;
    if (k == "origin") {
      cloud.origin = OriginFrom(value, "data['origin']");
      continue;
    }
    if (k == "colors") {
      if (n == 0) continue;
      const cv::Mat c = ImageView(value, "data['colors']", CV_8U, false, static_cast<int>(n), 3);
      for (std::size_t i = 0; i < n; ++i) cloud.colors.push_back({c.at<uint8_t>(i, 0), c.at<uint8_t>(i, 1), c.at<uint8_t>(i, 2)});
      continue;
    }
    std::vector<float> values = Floats(value, ("data['" + k + "']").c_str());
    if (values.size() != n) ArgumentError("data['" + k + "']", fmt::format("expected {} values, got {}", n, values.size()));
    cloud.properties.push_back({k, std::move(values)});
  }
  return cloud;
}

// A mesh dict (vertices, triangles, optional normals, colors, confidence) as a Mesh.
Mesh FullMeshFromDict(const py::dict& data) {
  Mesh mesh = MeshFrom(data, "data");
  const std::size_t n = mesh.vertices.size();
  if (data.contains("normals")) mesh.normals = Points(data["normals"], "data['normals']");
  if (data.contains("confidence")) mesh.confidence = Floats(data["confidence"], "data['confidence']");
  if (data.contains("colors") && n > 0) {
    const cv::Mat c = ImageView(data["colors"], "data['colors']", CV_8U, false, static_cast<int>(n), 3);
    for (std::size_t i = 0; i < n; ++i) mesh.colors.push_back({c.at<uint8_t>(i, 0), c.at<uint8_t>(i, 1), c.at<uint8_t>(i, 2)});
  }
  if ((!mesh.normals.empty() && mesh.normals.size() != n) || (!mesh.confidence.empty() && mesh.confidence.size() != n))
    ArgumentError("data", "normals and confidence need one entry per vertex");
  return mesh;
}

void WritePlyDict(const py::object& path, const py::dict& data) {
  const std::string p = PathOf(path, "path");
  if (data.contains("points")) {
    const PointCloud cloud = CloudFromDict(data);
    py::gil_scoped_release release;
    WritePly(p, cloud);
    return;
  }
  const Mesh mesh = FullMeshFromDict(data);
  py::gil_scoped_release release;
  WritePly(p, mesh);
}

void BindSparsification(py::module_& ev) {
  ev.def(
      "sparsification",
      [](const py::object& error, const py::object& confidence, int steps) {
        const std::vector<float> e = Floats(error, "error"), c = Floats(confidence, "confidence");
        SameLength(e, c, "error", "confidence");
        RequireFinite(e, "error");  // NaN confidences are allowed: they rank last
        if (steps < 1) ArgumentError("steps", fmt::format("must be at least 1, got {}", steps));
        Sparsification s;
        {
          py::gil_scoped_release release;
          s = ComputeSparsification(e, c, steps);
        }
        return SparsificationDict(s);
      },
      py::arg("error"), py::arg("confidence"), py::arg("steps") = 20, R"doc(
The sparsification curve of a confidence: keep the most confident 1/steps, 2/steps, … all of the
samples and take the mean error of those kept (ties enter together; NaN confidences rank last).
error, confidence: 1-D float arrays of one length (copied).
Returns a dict: fractions and curve (float64 arrays of `steps`), auc (mean of the curve),
auc_optimal (samples ranked by their own error) and auc_random (the mean error).)doc");

  ev.def(
      "sparsification_curve",
      [](const py::object& error, const py::object& score, int steps) {
        const std::vector<float> e = Floats(error, "error"), s = Floats(score, "score");
        SameLength(e, s, "error", "score");
        if (steps < 1) ArgumentError("steps", fmt::format("must be at least 1, got {}", steps));
        std::vector<double> curve;
        {
          py::gil_scoped_release release;
          curve = SparsificationCurve(e, s, steps);
        }
        return DoubleArray(curve);
      },
      py::arg("error"), py::arg("score"), py::arg("steps") = 20,
      "Mean kept error at each of `steps` fractions, keeping the highest score first (float64 array).");

  ev.def(
      "trapezoid_area",
      [](const py::object& curve) {
        const std::vector<float> c = Floats(curve, "curve");
        if (c.empty()) ArgumentError("curve", "is empty");
        return TrapezoidArea(std::vector<double>(c.begin(), c.end()));
      },
      py::arg("curve"),
      "The confidence literature's area under a sparsification curve: np.trapz(curve, dx=1/n), from the first "
      "density (Poggi et al., TPAMI 2021).");

  ev.def("optimal_binary_area", &OptimalBinaryArea, py::arg("bad_rate"),
         "The best possible area from density 0 to 1 for a 0/1 error of rate b: b + (1 − b)·ln(1 − b).");
}

// `confmap eval-stereo` on files, as the command's JSON.
py::object EvalStereoFiles(const py::object& left, const py::object& right, const py::object& gt, double gt_scale,
                           const py::object& options, int num_disparities) {
  StereoPairFiles pair;
  pair.left = PathOf(left, "left");
  pair.right = PathOf(right, "right");
  pair.gt = PathOf(gt, "gt");
  if (!(gt_scale > 0)) ArgumentError("gt_scale", fmt::format("must be positive, got {}", gt_scale));
  pair.gt_scale = gt_scale;
  StereoOptions o;
  ReadOptions(options, "options", o);
  if (num_disparities < 0) ArgumentError("num_disparities", "must be 0 (from the ground truth) or positive");
  nlohmann::json out;
  {
    py::gil_scoped_release release;
    out = StereoScoresJson(EvaluateStereoPair(pair, o, num_disparities));
    out["confidence"] = EnumToString(o.confidence.mode);
    out["features"] = EnumToString(o.features.kind);
  }
  return JsonToPython(out);
}

void BindStereoEvaluation(py::module_& ev) {
  ev.def(
      "eval_stereo",
      [](const py::object& disparity, const py::object& confidence, const py::object& gt) {
        const cv::Mat g = ImageView(gt, "gt", CV_32F, false, -1, -1);
        const cv::Mat d = ImageView(disparity, "disparity", CV_32F, false, g.rows, g.cols);
        cv::Mat c;
        if (!confidence.is_none()) c = ImageView(confidence, "confidence", CV_32F, false, g.rows, g.cols);
        StereoMetrics metrics;
        {
          py::gil_scoped_release release;
          metrics = EvaluateDisparity(d, c, g);
        }
        return StereoMetricsDict(metrics);
      },
      py::arg("disparity"), py::arg("confidence"), py::arg("gt"), R"doc(
Disparity accuracy and confidence quality against a ground-truth disparity, as eval-stereo scores
them. disparity, gt: float32 H×W pixels (NaN = none / unknown); confidence: float32 H×W or None.
Returns a dict: epe, bad2, bad3, bad4, bad2_est, bad3_est, density, auc, auc_optimal, auc_random,
auc_bad3, auc_bad3_optimal, auc_bad3_random, gt_pixels, estimated_pixels.)doc");

  ev.def(
      "eval_stereo_files",
      &EvalStereoFiles,
      py::arg("left"), py::arg("right"), py::arg("gt"), py::arg("gt_scale") = 1.0, py::arg("options") = py::none(),
      py::arg("num_disparities") = 0, R"doc(
`confmap eval-stereo` on image files: matches the pair with the stereo options (a dict with the
keys of the `stereo` section, or a YAML file), scores it against the ground truth (value /
gt_scale = disparity, 0 = unknown) and returns the same dict the command prints as JSON.
num_disparities 0 takes the range from the ground truth, as the command does.)doc");

  ev.def(
      "read_disparity",
      [](const py::object& path, double scale) {
        const std::string p = PathOf(path, "path");
        if (!(scale > 0)) ArgumentError("scale", fmt::format("must be positive, got {}", scale));
        return MatView(ReadGroundTruthDisparity(p, scale));
      },
      py::arg("path"), py::arg("scale") = 1.0,
      "A ground-truth disparity image (PNG, PGM or PFM; value / scale = pixels, 0 = unknown) as float32 H×W "
      "with NaN where unknown.");
}

void BindMeshEvaluation(py::module_& ev) {
  ev.def(
      "eval_mesh",
      [](const py::object& mesh, const py::object& truth, double tolerance, double spacing) {
        if (!(tolerance > 0 && tolerance <= kMaxEvaluationDistance))
          ArgumentError("tolerance", fmt::format("must be more than 0 and at most {} m, got {}", kMaxEvaluationDistance, tolerance));
        if (!(spacing > 0)) ArgumentError("spacing", fmt::format("must be positive, got {}", spacing));
        const Mesh a = MeshFrom(mesh, "mesh"), t = MeshFrom(truth, "truth");
        if (t.triangles.empty()) ArgumentError("truth", "the ground truth has no triangles");
        MeshAccuracy r;
        {
          py::gil_scoped_release release;
          r = EvaluateMesh(a, t, tolerance, spacing);
        }
        return py::dict(py::arg("accuracy_mean_m") = r.mean, py::arg("accuracy_rmse_m") = r.rmse,
                        py::arg("accuracy_p90_m") = r.p90, py::arg("completeness") = r.completeness,
                        py::arg("tolerance_m") = r.tolerance, py::arg("vertices") = r.vertices,
                        py::arg("truth_samples") = r.truth_samples);
      },
      py::arg("mesh"), py::arg("truth"), py::arg("tolerance") = 0.05, py::arg("spacing") = 0.02, R"doc(
Mesh accuracy (vertex → truth distances) and completeness (truth samples every `spacing` metres
within `tolerance` of the mesh), as `confmap eval-mesh` prints them. mesh, truth: mesh dicts
(vertices, triangles; copied) or PLY paths.)doc");

  ev.def(
      "mesh_distance",
      [](const py::object& points, const py::object& truth, double max_distance) {
        const std::vector<Eigen::Vector3f> p = Points(points, "points");
        RequireFinite(p, "points");
        const Mesh t = MeshFrom(truth, "truth");
        if (t.triangles.empty()) ArgumentError("truth", "the mesh has no triangles");
        if (!(max_distance > 0)) ArgumentError("max_distance", fmt::format("must be positive, got {}", max_distance));
        std::vector<float> d(p.size());
        {
          py::gil_scoped_release release;
          const MeshDistance distance(t, max_distance);
          for (std::size_t i = 0; i < p.size(); ++i) d[i] = static_cast<float>(distance.Distance(p[i]));
        }
        return FloatArray(d);
      },
      py::arg("points"), py::arg("truth"), py::arg("max_distance") = 1.0,
      "Exact distance from each point (N×3) to the triangles of `truth` (mesh dict or PLY path), capped at "
      "max_distance; N float32.");
}

void BindMapConfidenceQuality(py::module_& ev) {
  ev.def(
      "map_confidence_quality",
      [](const py::object& points, const py::object& distance, const py::object& confidence, const py::object& truth) {
        const std::vector<Eigen::Vector3f> p = Points(points, "points");
        const std::vector<float> d = Floats(distance, "distance");
        const std::vector<float> c = Floats(confidence, "confidence");
        RequireFinite(p, "points");
        RequireFinite(d, "distance");
        if (d.size() != p.size())
          ArgumentError("distance", fmt::format("expected one value per point ({}), got {}", p.size(), d.size()));
        if (c.size() != p.size())
          ArgumentError("confidence", fmt::format("expected one value per point ({}), got {}", p.size(), c.size()));
        if (p.empty()) ArgumentError("points", "no points to score");
        const Mesh t = MeshFrom(truth, "truth");
        if (t.triangles.empty()) ArgumentError("truth", "the mesh has no triangles");
        Sparsification s;
        {
          py::gil_scoped_release release;
          const MeshDistance to_truth(t, 1.0, 0.1);  // as `confmap run` scores map_confidence_auc
          s = MapConfidenceQuality(p, d, c, to_truth);
        }
        return SparsificationDict(s);
      },
      py::arg("points"), py::arg("distance"), py::arg("confidence"), py::arg("truth"), R"doc(
Does the map's confidence rank its errors? The sparsification of surface voxels' errors ranked by
their confidence, as metrics.json's map_confidence_auc: a voxel's error is how far its stored
distance |distance| is from the truth's distance at its centre. points N×3 voxel centres, distance
and confidence N (e.g. surface_voxels()'s), truth a mesh dict or PLY path.)doc");
}

void BindSimulation(py::module_& m) {
  py::class_<PySimulation>(m, "Simulation", R"doc(
A simulated underwater stereo sequence with ground truth, rendered frame by frame on request.
Index it or iterate over it; each frame is a dict: index, stamp_ns, time (s), left and right
(uint8 H×W rectified pair), depth (float32 H×W z-depth of the left camera, 0 = no surface),
regions (uint8 H×W surface kind) and T_world_cam (4×4 float64, the left camera).)doc")
      .def(py::init<const py::object&>(), py::arg("options") = py::none(),
           "options: None, a dict with the keys of `confmap defaults simulate`, or a YAML file of them.")
      .def("__len__", &PySimulation::size, "Frames in the sequence.")
      .def("__getitem__", &PySimulation::Frame, py::arg("index"), "Renders frame `index` (negative counts from the end).")
      .def("ground_truth_mesh", &PySimulation::GroundTruthMesh, py::arg("resolution") = 0.1,
           "The world's ground-truth mesh (kept to the water body) as a mesh dict; `resolution` metres per face edge.")
      .def_property_readonly("camera", [](const PySimulation& s) { return s.sim().rig.camera; },
                             "The rectified left camera (PinholeCamera).")
      .def_property_readonly("baseline", [](const PySimulation& s) { return s.sim().rig.baseline; },
                             "The stereo baseline, metres.")
      .def_property_readonly("options", [](const PySimulation& s) { return OptionsDict(s.options()); },
                             "The simulator options as a dict.");

  m.def(
      "write_dataset",
      [](const py::object& options, const py::object& out) {
        sim::SimulatorOptions o;
        ReadOptions(options, "options", o);
        const std::string dir = PathOf(out, "out");
        sim::Validate(o);
        sim::DatasetPaths paths;
        {
          py::gil_scoped_release release;
          const OutputFolder folder(dir);
          sim::ClearSimulationFolder(dir);
          paths = sim::WriteDataset(o, dir);
        }
        return py::dict(py::arg("root") = paths.root, py::arg("mesh") = paths.mesh,
                        py::arg("visible_mesh") = paths.visible_mesh, py::arg("frames") = paths.frames);
      },
      py::arg("options"), py::arg("out"),
      "Writes the simulation as `confmap simulate` does (EuRoC, or TUM with options {'format': 'tum'}); returns "
      "the paths and the frame count.");
}

void BindPly(py::module_& m) {
  m.def(
      "read_ply",
      [](const py::object& path) { return MeshDict(MeshFrom(path, "path")); }, py::arg("path"),
      "Vertices and triangles of a PLY mesh (binary or ASCII) as a mesh dict.");

  m.def(
      "write_ply",
      &WritePlyDict,
      py::arg("path"), py::arg("data"),
      "Writes a mesh dict (vertices, triangles, optional normals, colors, confidence) or a point dict (points, "
      "optional colors and float properties, e.g. surface_voxels()) as binary PLY.");
}

}  // namespace

void BindEvalAndSimulation(py::module_& m) {
  py::module_ ev = m.def_submodule("_eval", "Evaluation: the numbers `confmap eval-stereo` and `eval-mesh` print.");
  BindSparsification(ev);
  BindStereoEvaluation(ev);
  BindMeshEvaluation(ev);
  BindMapConfidenceQuality(ev);
  BindSimulation(m);
  BindPly(m);
}

}  // namespace confmap::python
