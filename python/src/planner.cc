// confmap.ViewPlanner: the next view on a Mapper's map, as `confmap explore` plans it.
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
#include "confmap/plan/inspection.h"
#include "confmap/plan/view_planner.h"
#include "confmap/stereo/calibration.h"
#include "confmap/sim/simulator.h"
#include "python/src/common.h"
#include "python/src/mapper.h"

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
    ViewPlannerOptions o;
    ReadOptions(options, "options", o);
    o.Validate("options");
    inspection_ = Inspection(o);
  }

  // Marks what a view flown from T_world_cam looked through (plan/viewed_space.h), in the map's frame.
  void RecordView(const py::object& T_world_cam) {
    const Transform T = RigidPose(T_world_cam, "T_world_cam");
    mapper_.cast<PyMapper&>().Locked([&](Mapper& mapper) {
      inspection_.RecordView(MapOf(mapper), T, mapper.last_stereo().depth, mapper.last_stereo().confidence);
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
      StereoConfidenceModel model;
      decision = inspection_.Next(MapOf(mapper), from[0].cast<double>(), decision_index, &model);
      best = model.best;
      pixels = model.pixels();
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
  static InspectedMap MapOf(const Mapper& mapper) {
    return {mapper.tsdf(), mapper.esdf(), mapper.camera(), mapper.origin().vector()};
  }

  py::object mapper_;  // keeps the Mapper alive
  Inspection inspection_;  // the views recorded with record_view and the confidence their frames got
};

}  // namespace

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

}  // namespace confmap::python
