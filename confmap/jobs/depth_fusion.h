// The depth-only mapping job behind `confmap fuse-depth`: a TUM RGB-D sequence in, a TSDF map's
// mesh, surface voxels, effective options and timings out. Owns: the per-frame loop (read depth
// and intensity, integrate), the output folder's contents and the figures reported.
// Fusion itself goes through the Mapper (mapper.h), as every job's does. Does not own: stereo
// (stereo/) or any file format's details (io/).
#pragma once

#include <cmath>
#include <functional>
#include <string>

#include "confmap/core/camera.h"
#include "confmap/esdf/esdf_integrator.h"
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
};

// Runs the whole job and writes OUT/mesh.ply, OUT/surface_voxels.ply, OUT/config.yaml and
// OUT/metrics.json, with esdf.enabled also OUT/esdf.ply and OUT/esdf_slice.png (every file written
// atomically, and only after every frame was fused).
DepthFusionReport RunDepthFusion(const DepthFusionOptions& options, const std::string& out_dir);

}  // namespace confmap
