// The facade over the mapping stages: a raw stereo pair with its cam0 pose in, a confidence-aware
// TSDF map out. Owns: running rectify → matcher → confidence → depth → TSDF per frame through one
// StereoRig, per-stage timings and filtering counts, meshes / surface voxels on request, and the
// map file of its own map (SaveMap / LoadMap). Does not own: reading data sets or calibration
// files, or the run's other outputs (jobs/dataset_run.h).
#pragma once

#include <memory>
#include <optional>

#include <opencv2/core.hpp>

#include "confmap/esdf/esdf_integrator.h"
#include "confmap/io/map_file.h"
#include "confmap/map/block_spill.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/stereo/stereo.h"
#include "confmap/stereo/stereo_rig.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

// Stereo depth is noisy in a way clean depth is not, so the Mapper's TSDF and mesh defaults differ
// from the plain structs': distances along the ray rather than tangent planes fitted to noisy
// neighbours, 1/z² weighting after stereo's depth error growth, and mesh thresholds on weight and
// confidence. docs/benchmarks.md gives the measurements behind them.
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
  o.voxel_confidence.neighbour_min_weight = o.min_weight;
  o.voxel_confidence.neighbour_min_confidence = o.min_confidence;
  return o;
}

// Where the map's frame sits in the world (map/origin.h).
struct MapOriginOptions {
  // true: taken from the first camera (zero within 1 km of the world origin, else that camera's
  // position rounded to whole blocks); false: x, y, z. A loaded map keeps its file's origin.
  bool automatic = true;
  double x = 0, y = 0, z = 0;  // world metres, when not automatic
};

template <class V>
void VisitFields(V& v, MapOriginOptions& o) {
  v("automatic", o.automatic);
  v("x", o.x);
  v("y", o.y);
  v("z", o.z);
}

struct MapperOptions {
  RectifyOptions rectify;  // how a raw rig is rectified (StereoRig::From); unused for rectified rigs
  StereoOptions stereo;
  TsdfOptions tsdf = StereoTsdfDefaults();
  MeshOptions mesh = StereoMeshDefaults();
  EsdfOptions esdf;  // enabled: the TSDF also allocates the free space it sees, and UpdateEsdf works
  int threads = 0;  // all stages; 0 = all cores (overrides the stages' own thread counts)
  // MiB the map's voxels may take; 0 = the memory available when a run starts. A run whose
  // estimate (map_memory.h) exceeds it stops before the first frame, unless eviction is on
  // (EnableEviction): then blocks far from the camera move to a spill file to stay under it.
  double max_memory_mb = 0;
  MapOriginOptions origin;
};

template <class V>
void VisitFields(V& v, MapperOptions& o) {
  v("rectify", o.rectify);
  v("stereo", o.stereo);
  v("tsdf", o.tsdf);
  v("mesh", o.mesh);
  v("esdf", o.esdf);
  v("threads", o.threads);
  v("max_memory_mb", o.max_memory_mb);
  v("origin", o.origin);
}

// What happened to one frame, for progress lines and metrics.
struct MapperFrameStats {
  double rectify_ms = 0;      // remapping the raw pair (0 for a rectified rig)
  double stereo_ms = 0;       // the matcher's own time, features included (StereoFrame::matcher_ms)
  double confidence_ms = 0;
  double depth_ms = 0;
  double integration_ms = 0;
  std::size_t pixels = 0;           // left image pixels
  std::size_t matched = 0;          // with a disparity
  std::size_t kept = 0;             // with a depth after the confidence and range cuts
  std::size_t voxels_updated = 0;
  std::size_t blocks_evicted = 0;   // moved to the spill file after this frame (eviction on)
  std::size_t blocks_restored = 0;  // brought back before it, the camera having returned
};

class Mapper {
 public:
  // A stereo mapper for the pairs of `rig`.
  Mapper(const MapperOptions& options, const StereoRig& rig);
  // A stereo mapper for a calibrated rig's raw images of `image_size` (empty: the calibration's):
  // Mapper(options, StereoRig::From(calibration, image_size, options.rectify)).
  Mapper(const MapperOptions& options, const StereoCalibration& calibration, cv::Size image_size = cv::Size());
  // A depth mapper (IntegrateDepth only): `camera` is the depth camera; options.stereo is unused.
  Mapper(const MapperOptions& options, const PinholeCamera& camera);
  ~Mapper();

  // Fuses one raw pair (8-bit grey or colour, the rig's size) seen from T_world_cam0 (the raw
  // left camera): Fuse(Prepare(left, right), T_world_cam0).
  MapperFrameStats Integrate(const cv::Mat& left, const cv::Mat& right, const Transform& T_world_cam0);

  // A pair's stereo depth, ready to fuse. Stereo is most of a frame's time and needs nothing of
  // the map, so a run computes it for the next frames while it fuses this one.
  struct PreparedPair {
    StereoFrame stereo;
    cv::Mat left_grey;  // the rectified intensity the map stores
    double rectify_ms = 0;
  };
  // Gives the stereo stage `slots` matchers (at least one), so that Prepare can run on that many
  // threads at once. Not while a Prepare runs.
  void SetStereoSlots(std::size_t slots);
  // Rectifies one raw pair and computes its stereo with matcher `slot`: calls with different
  // slots may run concurrently, with each other and with Fuse; calls with one slot may not.
  PreparedPair Prepare(const cv::Mat& left, const cv::Mat& right, std::size_t slot = 0);
  // Fuses a prepared pair seen from T_world_cam0 (the raw left camera; the rig's T_cam0_rect
  // turns it into the rectified camera's pose); frames are fused in the order they are given.
  MapperFrameStats Fuse(PreparedPair pair, const Transform& T_world_cam0);

  // Fuses depth from any source (a depth camera, another network) seen from T_world_cam; the
  // frame's depth, confidence and intensity must have the Mapper's camera size (its camera and
  // pose fields are set here). The first frame fixes an automatic origin; a camera beyond the
  // map's reach from it (GridGeometry::Reach) is refused.
  MapperFrameStats IntegrateDepth(DepthFrame frame, const Transform& T_world_cam);

  // The world position of the map's (0, 0, 0): the layers, meshes and clouds are relative to it.
  // Zero until the first frame where automatic.
  const MapOrigin& origin() const { return origin_; }

  // Keeps the map's voxels under options.max_memory_mb (> 0): after a frame leaves them above it,
  // the blocks farther than EvictionRadius() from the camera move to a spill file at `spill_path`
  // (removed when the Mapper goes), and come back before a frame whose camera is within that
  // radius again. The radius holds every block a frame can touch or mesh, so a map with eviction
  // equals the map without it. Whole-map reads (the mesh, the voxels, the map file) bring every
  // block back first, so they need the whole map's memory. Throws with the ESDF on (its layer
  // is not spilled) or without a cap.
  void EnableEviction(const std::string& spill_path);
  // max_depth + τ + two block diagonals, metres.
  double EvictionRadius() const;
  // Blocks in the spill file now, and the most the map held in memory at once (MiB of voxels).
  std::size_t spilled_blocks() const;
  double peak_resident_mb() const { return peak_resident_mb_; }
  double resident_mb() const;
  // Brings every spilled block back (before whole-map reads; they call it themselves).
  void RestoreAll();

  // Brings the ESDF up to date with the TSDF blocks changed since the last call (incremental);
  // returns the milliseconds it took. Throws unless the options enable the ESDF.
  double UpdateEsdf();
  // The ESDF of the whole map recomputed in one batch, for jobs that need it once at the end.
  double RebuildEsdf();
  const EsdfLayer& esdf() const { return esdf_; }

  // Re-meshes the blocks changed since the last call (incremental, for live views); returns the
  // milliseconds it took. mesh() is then identical to ExtractMesh() (without eviction: the mesher
  // drops the parts of spilled blocks and re-meshes them when they return).
  double UpdateMesh();
  const IncrementalMesher& mesher() const { return mesher_; }
  Mesh mesh() const;

  // The whole map meshed in one batch.
  Mesh ExtractMesh();
  Mesh ExtractMesh(const MeshOptions& options);
  PointCloud SurfaceVoxels();
  PointCloud SurfaceVoxels(const MeshOptions& options);

  // Writes the map (TSDF, the ESDF when enabled, the options) as a map file; `frames` and
  // `last_time` say how far the sequence got, for a later resume.
  void SaveMap(const std::string& path, int64_t frames, double last_time);
  // Replaces the map with the one in a map file (to resume or re-mesh it). Throws naming the file
  // when its voxel size or block size differ from this Mapper's options. Returns what the file says.
  MapFileInfo LoadMap(const std::string& path);

  // The blocks in memory (all of the map unless eviction spilled some; RestoreAll first to read all).
  const TsdfLayer& tsdf() const { return layer_; }
  const PinholeCamera& camera() const { return camera_; }  // the rectified left camera, or the depth camera
  const StereoRig* rig() const { return rig_ ? &*rig_ : nullptr; }  // null for a depth mapper
  const MapperOptions& options() const { return options_; }
  const StereoFrame& last_stereo() const { return last_; }  // disparity, confidence, depth of the last frame

 private:
  MapperOptions options_;
  PinholeCamera camera_;
  std::optional<StereoRig> rig_;  // empty for a depth mapper
  std::vector<std::unique_ptr<StereoDepth>> stereo_;  // the slots; empty for a depth mapper
  std::unique_ptr<TsdfIntegrator> integrator_;
  TsdfLayer layer_;
  EsdfLayer esdf_;
  IncrementalMesher mesher_;
  StereoFrame last_;
  Transform InMapFrame(const Transform& T_world_cam, MapOrigin& origin) const;

  std::unique_ptr<BlockSpill<TsdfVoxel, TsdfBlockSummary>> spill_;  // null: eviction off
  double peak_resident_mb_ = 0;
  MapOrigin origin_;
  bool origin_fixed_ = false;  // given, taken from the first frame or from a loaded map
};

}  // namespace confmap
