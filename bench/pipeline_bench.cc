// The whole pipeline on a simulated 720×540 tank lap: ms per frame for each stage and frames/s,
// with the Mapper's defaults (the realtime preset) on 2 threads (rendering excluded: frames are
// rendered first). The mesh is kept up to date after every frame as a live view would (changed
// blocks only, outside `total`) and compared with one full re-mesh of the final map.
//   build/bench/pipeline_bench [--frames N] [--threads T] [--preset P] [--sgbm-mode M] [--confidence C]
// The presets side by side, each as `confmap run --preset P` maps a data set (files read, outputs
// written), in a process of its own so that each peak RSS is its own:
//   build/bench/pipeline_bench --dataset DIR [--threads T] [--weights raftstereo.pth] [--out DIR]
// prints fps, stage ms, peak RSS, accuracy, completeness and the map confidence AUC / random (over
// every surface voxel, docs/configuration.md) per preset; paper runs only with --weights.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "confmap/core/timer.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"
#include "confmap/sim/simulator.h"

namespace {

// Runs `confmap run`'s job for each preset in a child process; returns the exit status.
int ComparePresets(const std::string& dataset, const std::string& out, int threads, const std::string& weights) {
  using namespace confmap;
  std::printf("%-9s %7s %10s %10s %11s %9s %8s %8s %12s\n", "preset", "fps", "stereo_ms", "conf_ms", "integ_ms",
              "rss_mb", "acc_mm", "compl", "auc/random");
  for (Preset preset : {Preset::kRealtime, Preset::kQuality, Preset::kPaper}) {
    const std::string name = EnumToString(preset), dir = out + "/" + name;
    if (preset == Preset::kPaper && weights.empty()) {
      std::printf("%-9s (skipped: give --weights, a RAFT-Stereo checkpoint)\n", name.c_str());
      continue;
    }
    std::fflush(stdout);
    const pid_t child = fork();
    if (child == 0) {
      RunOptions o;
      o.dataset = dataset;
      o.preset = LoadWithPreset(YAML::Node(), "", preset, o, o.mapper);
      if (preset == Preset::kPaper) o.mapper.stereo.raft.weights = weights;
      o.mapper.threads = threads;
      try {
        RunDataset(o, dir);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "pipeline_bench: %s: %s\n", name.c_str(), e.what());
        _exit(1);
      }
      _exit(0);
    }
    int status = 0;
    waitpid(child, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return 1;
    const nlohmann::json m = nlohmann::json::parse(std::ifstream(dir + "/metrics.json"));
    const auto& ms = m.at("stage_ms");
    std::printf("%-9s %7.2f %10.1f %10.1f %11.1f %9.0f %8.2f %8.3f %12.3f\n", name.c_str(), m.at("fps").get<double>(),
                ms.at("stereo").get<double>(), ms.at("confidence").get<double>(), ms.at("integration").get<double>(),
                m.at("peak_rss_mb").get<double>(), 1e3 * m.value("accuracy_mean_m", 0.0), m.value("completeness", 0.0),
                m.value("map_confidence_auc_all", 0.0) / std::max(m.value("map_confidence_auc_all_random", 1.0), 1e-12));
  }
  return 0;
}

// The in-memory mode: the first `frames` of a simulated lap, rendered first, mapped with `options`.
int MapInMemory(int frames, int threads, confmap::MapperOptions options) {
  using namespace confmap;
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

}  // namespace

int main(int argc, char** argv) {
  using namespace confmap;
  int frames = 40, threads = 2;
  std::string dataset, weights, out_dir = "pipeline_bench_presets";
  MapperOptions options;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--dataset")) dataset = argv[i + 1];
    if (!std::strcmp(argv[i], "--weights")) weights = argv[i + 1];
    if (!std::strcmp(argv[i], "--out")) out_dir = argv[i + 1];
    if (!std::strcmp(argv[i], "--preset"))
      LoadWithPreset(YAML::Node(), "", EnumFromString<Preset>(argv[i + 1], "--preset"), options, options);
    if (!std::strcmp(argv[i], "--sgbm-mode"))
      options.stereo.sgbm.mode = EnumFromString<SgbmMode>(argv[i + 1], "--sgbm-mode");
    if (!std::strcmp(argv[i], "--confidence"))
      options.stereo.confidence.mode = EnumFromString<ConfidenceMode>(argv[i + 1], "--confidence");
  }
  if (!dataset.empty()) return ComparePresets(dataset, out_dir, threads, weights);
  return MapInMemory(frames, threads, options);
}
