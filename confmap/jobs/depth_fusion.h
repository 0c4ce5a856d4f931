// The depth-only mapping job behind `confmap fuse-depth` (a TUM RGB-D folder) and `confmap run
// --bag --depth-topic` (a depth camera's topics): a depth sequence in, a TSDF map's mesh, surface
// voxels, effective options and figures out. Owns: the per-frame loop (read depth, confidence and
// intensity, integrate), the output folder's contents and the figures reported.
// Fusion itself goes through the Mapper (mapper.h), as every job's does. Does not own: stereo
// (stereo/) or any file or message format's details (io/, ros/).
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "confmap/core/camera.h"
#include "confmap/esdf/esdf_integrator.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

// Depth sensors are noisy too, so fuse-depth stores the distance along the ray rather than to a
// tangent plane fitted to noisy neighbours: on the 300-frame tank sequence with σ = 0.005·z²
// depth noise (bench/tsdf_bench, docs/benchmarks.md) the plane distance more than doubles the
// mean mesh error. The other TSDF fields keep the plain struct's defaults.
inline TsdfOptions DepthTsdfDefaults() {
  TsdfOptions o;
  o.distance = DistanceModel::kRay;
  return o;
}

struct DepthFusionOptions {
  std::string tum;             // TUM RGB-D folder
  double fx = NAN, fy = NAN;   // pixels; required
  double cx = NAN, cy = NAN;   // pixels; required
  double depth_scale = 5000;   // depth PNG value per metre (TUM: 5000)
  double max_time_difference = 0.02;  // seconds between a depth image and its pose
  TsdfOptions tsdf = DepthTsdfDefaults();
  MeshOptions mesh;
  EsdfOptions esdf;  // enabled: free space is allocated and the ESDF of the final map written out
  double max_memory_mb = 0;  // MiB the map may take (estimated before the first frame); 0 = the memory available
  MapOriginOptions origin;   // as mapper.origin of a run
  EvaluationOptions evaluation;  // against a ground-truth mesh, where the sequence has one

  void Validate() const;
};

template <class V>
void VisitFields(V& v, DepthFusionOptions& o) {
  v("tum", o.tum);
  v("fx", o.fx);
  v("fy", o.fy);
  v("cx", o.cx);
  v("cy", o.cy);
  v("depth_scale", o.depth_scale);
  v("max_time_difference", o.max_time_difference);
  v("tsdf", o.tsdf);
  v("mesh", o.mesh);
  v("esdf", o.esdf);
  v("origin", o.origin);
  v("max_memory_mb", o.max_memory_mb);
  v("evaluation", o.evaluation);
}

struct DepthFusionReport {
  std::size_t frames = 0;
  double integration_s = 0;  // integration only, no file I/O
  double mesh_s = 0;
  double esdf_s = 0;  // batch ESDF of the final map; 0 unless esdf.enabled
  std::size_t blocks = 0;
  std::size_t esdf_voxels = 0;  // observed ESDF voxels
  std::size_t mesh_vertices = 0, mesh_triangles = 0, surface_voxels = 0;
  double peak_rss_mb = 0;
  std::optional<MeshAccuracy> accuracy;  // against the sequence's ground truth, if it has one
  nlohmann::json metrics;                // metrics.json as written
};

// Depth frames from any source, in time order.
struct DepthSequence {
  PinholeCamera camera;                  // of the depth images
  std::vector<Transform> T_world_cam;    // the depth camera's pose at each frame
  std::vector<double> times;             // seconds
  // Frame i's depth (CV_32F metres), confidence (CV_32F in [0, 1], or empty) and intensity (or
  // empty), called once per frame in order; throws confmap::Error naming the file or message.
  std::function<DepthFrame(std::size_t)> read;
  std::string ground_truth_mesh;         // PLY to score the mesh against; empty = none
};

// The frames of options.tum, with confidence.txt's images where it has one.
DepthSequence ReadTumDepthSequence(const DepthFusionOptions& options);

// Fuses every frame of `sequence` and writes OUT/mesh.ply, mesh.glb, surface_voxels.ply,
// trajectory.txt, view.html (where the build has the viewer), `config_yaml` as config.yaml and
// metrics.json, with esdf.enabled also esdf.ply and esdf_slice.png (every file written atomically,
// and only after every frame was fused). metrics.json holds the report's figures, the accuracy
// against sequence.ground_truth_mesh when there is one, and `extra_metrics` (the input's counts).
// config_yaml receives the TSDF options in effect (the ESDF makes the TSDF keep free space).
DepthFusionReport FuseDepthSequence(const DepthSequence& sequence, const DepthFusionOptions& options,
                                    const std::string& out_dir,
                                    const std::function<std::string(const TsdfOptions&)>& config_yaml,
                                    const std::function<nlohmann::json()>& extra_metrics = {});

// `confmap fuse-depth`: ReadTumDepthSequence, then FuseDepthSequence echoing `options`.
DepthFusionReport RunDepthFusion(const DepthFusionOptions& options, const std::string& out_dir);

}  // namespace confmap
