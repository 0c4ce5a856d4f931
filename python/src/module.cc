// The `confmap._confmap` extension: its parts bound in one module (convert.cc: the conversions at
// the boundary; mapper.cc: the Mapper, the camera, the stereo stage and the default options;
// planner.cc: the view planner; eval_sim.cc: evaluation, simulation and PLY files; jobs.cc: the
// jobs that write a run's folder).
#include "python/src/common.h"
#include "python/src/mapper.h"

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
