// The jobs that write a run's folder, for scripts and batch mapping (confmap.batch): `run` as
// `confmap run` does it, and `merge_maps` as `confmap merge`.
#include <string>

#include "confmap/jobs/dataset_run.h"
#include "confmap/jobs/map_tools.h"
#include "confmap/pipeline/presets.h"
#include "python/src/common.h"
#ifdef CONFMAP_WITH_ROS
#include "ros/bag_run.h"
#endif

namespace confmap::python {
namespace {

// The options `confmap run --config` would use: the preset (the options' own, else realtime) first,
// then the options over it.
RunOptions RunOptionsFrom(const py::object& options) {
  RunOptions o;
  o.preset = ReadOptionsWithPreset(options, "options", o, o.mapper);
  return o;
}

py::object Run(const std::string& out, const std::string& dataset, const std::string& bag, const py::object& options) {
  RunOptions o = RunOptionsFrom(options);
  if (!dataset.empty()) o.dataset = dataset;
  if (!bag.empty()) o.bag.path = bag;
  o.ValidateInput();
  nlohmann::json metrics;
  {
    py::gil_scoped_release release;
    if (!o.tum.path.empty()) {
      metrics = RunTum(o, out);
    } else if (!o.bag.path.empty()) {
#ifdef CONFMAP_WITH_ROS
      metrics = ros1::RunBag(o, out);
#else
      Fail("bag: this build has no ROS 1 support (build with -DCONFMAP_WITH_ROS=ON)");
#endif
    } else {
      metrics = RunDataset(o, out);
    }
  }
  return JsonToPython(metrics);
}

py::object Merge(const std::string& a, const std::string& b, const std::string& out) {
  nlohmann::json info;
  {
    py::gil_scoped_release release;
    info = MergeMaps(a, b, out);
  }
  return JsonToPython(info);
}

}  // namespace

void BindJobs(py::module_& m) {
  m.def("run", &Run, py::arg("out"), py::arg("dataset") = "", py::arg("bag") = "", py::arg("options") = py::none(),
        R"doc(
Maps a data set into the folder `out` exactly as `confmap run` does (the same files: mesh.ply,
surface_voxels.ply, view.html, config.yaml, metrics.json, …) and returns the metrics as a dict.

dataset: an EuRoC/ASL folder; or bag: a ROS 1 bag (its topics in options["bag"]); or neither, with
options["tum"] naming a TUM RGB-D depth folder as `confmap fuse-depth` maps it. options: a dict
with the keys of `confmap run`'s config.yaml (confmap.default_options("run")), "preset" first, or
a YAML file of them; save_map in it also writes the map file. Raises confmap.Error on bad input.)doc");
  m.def("merge_maps", &Merge, py::arg("a"), py::arg("b"), py::arg("out"), R"doc(
Fuses map file `b` into map file `a` with a's weight update rule, as `confmap merge a b --out out`
does, and writes `out`. Returns the merged map's figures as a dict (frames, blocks, …).)doc");
}

}  // namespace confmap::python
