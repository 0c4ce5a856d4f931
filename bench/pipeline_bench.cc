// The whole pipeline on a simulated 720×540 tank lap: ms per frame for each stage and frames/s,
// with the Mapper's defaults on 2 threads (rendering excluded: frames are rendered first). The mesh
// is kept up to date after every frame as a live view would (changed blocks only, outside `total`)
// and compared with one full re-mesh of the final map.
//   build/bench/pipeline_bench [--frames N] [--threads T] [--sgbm-mode M] [--confidence C]
// (--sgbm-mode census --confidence agreement: the real-time configuration, docs/benchmarks.md)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/core/timer.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/sim/simulator.h"

int main(int argc, char** argv) {
  using namespace confmap;
  int frames = 40, threads = 2;
  MapperOptions options;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--sgbm-mode"))
      options.stereo.sgbm.mode = EnumFromString<SgbmMode>(argv[i + 1], "--sgbm-mode");
    if (!std::strcmp(argv[i], "--confidence"))
      options.stereo.confidence.mode = EnumFromString<ConfidenceMode>(argv[i + 1], "--confidence");
  }
  sim::SimulatorOptions so;
  so.trajectory.frames = 150;  // frame spacing of a full lap; the first `frames` of it are mapped
  const sim::Simulation sim = sim::MakeSimulation(so);
  std::vector<sim::StereoFrame> pairs;
  for (int k = 0; k < frames; ++k) pairs.push_back(sim.Render(k));

  options.threads = threads;
  Mapper mapper(options, StereoRig::Rectified(sim.rig.camera, sim.rig.baseline));
  double stereo = 0, confidence = 0, depth = 0, integration = 0, mesh_update = 0, mesh_update_max = 0, meshing = 0;
  Timer wall;
  for (int k = 0; k < frames; ++k) {
    const MapperFrameStats s = mapper.Integrate(pairs[k].left, pairs[k].right, sim.poses[k].T_world_cam);
    stereo += s.stereo_ms;
    confidence += s.confidence_ms;
    depth += s.depth_ms;
    integration += s.integration_ms;
    Timer mesh_timer;
    const double update_ms = mapper.UpdateMesh();
    mesh_update += update_ms;
    mesh_update_max = std::max(mesh_update_max, update_ms);
    meshing += 1e3 * mesh_timer.Seconds();
  }
  const double seconds = wall.Seconds() - 1e-3 * meshing;
  Timer join_timer;
  const Mesh incremental = mapper.mesh();
  const double join_ms = 1e3 * join_timer.Seconds();
  Timer mesh_timer;
  const Mesh mesh = mapper.ExtractMesh();
  const double mesh_ms = 1e3 * mesh_timer.Seconds();
  bool same = incremental.vertices == mesh.vertices && incremental.triangles.size() == mesh.triangles.size();
  for (std::size_t i = 0; same && i < mesh.triangles.size(); ++i) same = incremental.triangles[i] == mesh.triangles[i];
  const nlohmann::json out = {{"frames", frames},
                              {"threads", threads},
                              {"sgbm_mode", EnumToString(options.stereo.sgbm.mode)},
                              {"confidence", EnumToString(options.stereo.confidence.mode)},
                              {"resolution", {sim.rig.camera.width, sim.rig.camera.height}},
                              {"ms_per_frame",
                               {{"stereo", stereo / frames},
                                {"confidence", confidence / frames},
                                {"depth", depth / frames},
                                {"integration", integration / frames},
                                {"total", 1e3 * seconds / frames}}},
                              {"fps", frames / seconds},
                              {"mesh_update_ms_per_frame", mesh_update / frames},
                              {"mesh_update_ms_max", mesh_update_max},
                              {"mesh_join_ms", join_ms},
                              {"full_remesh_ms", mesh_ms},
                              {"incremental_mesh_identical", same},
                              {"blocks", mapper.tsdf().size()},
                              {"mesh_triangles", mesh.triangles.size()},
                              {"peak_rss_mb", PeakRssMb()}};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
