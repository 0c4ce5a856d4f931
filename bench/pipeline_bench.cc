// The whole pipeline on a simulated 720×540 tank lap: ms per frame for each stage and frames/s,
// with the Mapper's defaults on 2 threads (rendering excluded: frames are rendered first).
//   build/bench/pipeline_bench [--frames N] [--threads T]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/core/timer.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/sim/simulator.h"

int main(int argc, char** argv) {
  int frames = 40, threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
  }
  using namespace confmap;
  sim::SimulatorOptions so;
  so.trajectory.frames = 150;  // frame spacing of a full lap; the first `frames` of it are mapped
  const sim::Simulation sim = sim::MakeSimulation(so);
  std::vector<sim::StereoFrame> pairs;
  for (int k = 0; k < frames; ++k) pairs.push_back(sim.Render(k));

  MapperOptions options;
  options.threads = threads;
  Mapper mapper(options, sim.rig.camera, sim.rig.baseline);
  double stereo = 0, confidence = 0, depth = 0, integration = 0;
  Timer wall;
  for (int k = 0; k < frames; ++k) {
    const MapperFrameStats s = mapper.Integrate(pairs[k].left, pairs[k].right, sim.poses[k].T_world_cam, 0.0);
    stereo += s.stereo_ms;
    confidence += s.confidence_ms;
    depth += s.depth_ms;
    integration += s.integration_ms;
  }
  const double seconds = wall.Seconds();
  Timer mesh_timer;
  const Mesh mesh = mapper.ExtractMesh();
  const double mesh_ms = 1e3 * mesh_timer.Seconds();
  const nlohmann::json out = {{"frames", frames},
                              {"threads", threads},
                              {"resolution", {sim.rig.camera.width, sim.rig.camera.height}},
                              {"ms_per_frame",
                               {{"stereo", stereo / frames},
                                {"confidence", confidence / frames},
                                {"depth", depth / frames},
                                {"integration", integration / frames},
                                {"total", 1e3 * seconds / frames}}},
                              {"fps", frames / seconds},
                              {"mesh_ms", mesh_ms},
                              {"blocks", mapper.tsdf().size()},
                              {"mesh_triangles", mesh.triangles.size()},
                              {"peak_rss_mb", PeakRssMb()}};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
