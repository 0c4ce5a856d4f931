// The facade over the mapping stages: a rectified stereo pair with T_world_cam in, a
// confidence-aware TSDF map out. Owns: running matcher → confidence → depth →
// TSDF per frame, per-stage timings and filtering counts, and meshes / surface voxels on request.
// Does not own: reading data sets, rectifying raw images (callers do both), or writing files.
#pragma once

#include <memory>

#include <opencv2/core.hpp>

#include "confmap/esdf/esdf_integrator.h"
#include "confmap/io/map_file.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/stereo/stereo.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

// Stereo depth is noisy in a way clean depth is not, so the Mapper's TSDF and mesh defaults differ
// from the plain structs': distances along the ray rather than tangent planes fitted to noisy
// neighbours, 1/z² weighting after stereo's depth error growth, and mesh thresholds on weight and
// confidence. docs/configuration.md gives the measurements behind them.
inline TsdfOptions StereoTsdfDefaults() {
  TsdfOptions o;
  o.distance = DistanceModel::kRay;
  o.weighting = Weighting::kConfidenceInverseSquare;
  return o;
}
inline MeshOptions StereoMeshDefaults() {
  MeshOptions o;
  o.min_weight = 0.5f;
  o.min_confidence = 0.5f;
  return o;
}

struct MapperOptions {
  StereoOptions stereo;
  TsdfOptions tsdf = StereoTsdfDefaults();
  MeshOptions mesh = StereoMeshDefaults();
  EsdfOptions esdf;  // enabled: the TSDF also allocates the free space it sees, and UpdateEsdf works
  int threads = 0;  // all stages; 0 = all cores (overrides the stages' own thread counts)
  // MiB the map may take: a run whose estimate (map_memory.h) exceeds it stops before the first
  // frame; 0 = the memory available when the run starts.
  double max_memory_mb = 0;
};

template <class V>
void VisitFields(V& v, MapperOptions& o) {
  v("stereo", o.stereo);
  v("tsdf", o.tsdf);
  v("mesh", o.mesh);
  v("esdf", o.esdf);
  v("threads", o.threads);
  v("max_memory_mb", o.max_memory_mb);
}

// What happened to one frame, for progress lines and metrics.
struct MapperFrameStats {
  double stereo_ms = 0;       // the matcher's own time, features included (StereoMatch::matcher_ms)
  double confidence_ms = 0;
  double depth_ms = 0;
  double integration_ms = 0;
  std::size_t pixels = 0;           // left image pixels
  std::size_t matched = 0;          // with a disparity
  std::size_t kept = 0;             // with a depth after the confidence and range cuts
  std::size_t voxels_updated = 0;
};

class Mapper {
 public:
  // A stereo mapper: `camera` and `baseline` describe the rectified pair (left camera, metres).
  Mapper(const MapperOptions& options, const PinholeCamera& camera, double baseline);
  // A depth mapper (IntegrateDepth only): `camera` is the depth camera; options.stereo is unused.
  Mapper(const MapperOptions& options, const PinholeCamera& camera);
  ~Mapper();

  // Fuses one rectified pair (8-bit grey or colour) seen from T_world_cam (left camera).
  MapperFrameStats Integrate(const cv::Mat& left, const cv::Mat& right, const Transform& T_world_cam, double time);

  // Fuses depth from any source (a depth camera, another network) seen from T_world_cam; the
  // frame's depth, confidence and intensity must have the Mapper's camera size (its camera and
  // pose fields are set here).
  MapperFrameStats IntegrateDepth(DepthFrame frame, const Transform& T_world_cam);

  // Brings the ESDF up to date with the TSDF blocks changed since the last call (incremental);
  // returns the milliseconds it took. Throws unless the options enable the ESDF.
  double UpdateEsdf();
  // The ESDF of the whole map recomputed in one batch, for jobs that need it once at the end.
  double RebuildEsdf();
  const EsdfLayer& esdf() const { return esdf_; }

  // Re-meshes the blocks changed since the last call (incremental, for live views); returns the
  // milliseconds it took. mesh() is then identical to ExtractMesh().
  double UpdateMesh();
  const IncrementalMesher& mesher() const { return mesher_; }
  Mesh mesh() const { return mesher_.Assemble(); }

  // The whole map meshed in one batch.
  Mesh ExtractMesh() const;
  Mesh ExtractMesh(const MeshOptions& options) const;
  PointCloud SurfaceVoxels() const;

  // Writes the map (TSDF, the ESDF when enabled, the options) as a map file; `frames` and
  // `last_time` say how far the sequence got, for a later resume.
  void SaveMap(const std::string& path, int64_t frames, double last_time) const;
  // Replaces the map with the one in a map file (to resume or re-mesh it). Throws naming the file
  // when its voxel size or block size differ from this Mapper's options. Returns what the file says.
  MapFileInfo LoadMap(const std::string& path);

  const TsdfLayer& tsdf() const { return layer_; }
  const PinholeCamera& camera() const { return camera_; }
  const MapperOptions& options() const { return options_; }
  const StereoFrame& last_stereo() const { return last_; }  // disparity, confidence, depth of the last frame

 private:
  MapperOptions options_;
  PinholeCamera camera_;
  double baseline_;
  std::unique_ptr<StereoDepth> stereo_;  // null for a depth mapper
  std::unique_ptr<TsdfIntegrator> integrator_;
  TsdfLayer layer_;
  EsdfLayer esdf_;
  IncrementalMesher mesher_;
  StereoFrame last_;
};

}  // namespace confmap
