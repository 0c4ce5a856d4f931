#include "confmap/pipeline/mapper.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "confmap/core/timer.h"

namespace confmap {
namespace {

// The effective options: one thread count for every stage, free space for the ESDF.
MapperOptions Effective(MapperOptions o) {
  if (o.threads < 0) Fail("mapper.threads: expected 0 (all cores) or more, got {}", o.threads);
  if (!(std::isfinite(o.origin.x) && std::isfinite(o.origin.y) && std::isfinite(o.origin.z)))
    Fail("mapper.origin: expected finite world coordinates, got ({}, {}, {})", o.origin.x, o.origin.y, o.origin.z);
  if (o.threads != 0) o.stereo.threads = o.tsdf.threads = o.mesh.threads = o.esdf.threads = o.threads;
  if (o.esdf.enabled) o.tsdf.allocate_free_space = true;
  return o;
}

}  // namespace

Mapper::Mapper(const MapperOptions& options, const PinholeCamera& camera)
    : options_(Effective(options)),
      camera_(camera),
      integrator_(MakeTsdfIntegrator(options_.tsdf)),
      layer_(GridGeometry(options_.tsdf.voxel_size, options_.tsdf.voxels_per_side)),
      esdf_(layer_.geometry()),
      mesher_(options_.mesh) {
  if (options_.esdf.enabled) options_.esdf.Validate("mapper.esdf", options_.tsdf.voxel_size);
  camera_.Validate("camera");
  if (!options_.origin.automatic) {
    origin_ = {options_.origin.x, options_.origin.y, options_.origin.z};
    origin_fixed_ = true;
  }
}

Mapper::Mapper(const MapperOptions& options, const StereoRig& rig) : Mapper(options, rig.camera()) {
  rig_ = rig;
  SetStereoSlots(1);
}

Mapper::Mapper(const MapperOptions& options, const StereoCalibration& calibration, cv::Size image_size)
    : Mapper(options, StereoRig::From(calibration, image_size, options.rectify)) {}

void Mapper::SetStereoSlots(std::size_t slots) {
  if (!rig_) Fail("mapper: built for depth input (no stereo baseline); use IntegrateDepth");
  slots = std::max<std::size_t>(slots, 1);
  while (stereo_.size() > slots) stereo_.pop_back();
  while (stereo_.size() < slots) stereo_.push_back(std::make_unique<StereoDepth>(options_.stereo));
}

Mapper::~Mapper() = default;

MapperFrameStats Mapper::Integrate(const cv::Mat& left, const cv::Mat& right, const Transform& T_world_cam0) {
  return Fuse(Prepare(left, right), T_world_cam0);
}

Mapper::PreparedPair Mapper::Prepare(const cv::Mat& left, const cv::Mat& right, std::size_t slot) {
  if (stereo_.empty()) Fail("mapper: built for depth input (no stereo baseline); use IntegrateDepth");
  if (slot >= stereo_.size()) Fail("mapper: stereo slot {} of {}", slot, stereo_.size());
  if (left.size() != right.size()) Fail("stereo pair: left is {}x{}, right {}x{}", left.cols, left.rows, right.cols, right.rows);
  // Grey first: a colour pair is then remapped on one channel rather than three.
  cv::Mat left_grey = left, right_grey = right;
  if (left.channels() == 3) cv::cvtColor(left, left_grey, cv::COLOR_BGR2GRAY);
  if (right.channels() == 3) cv::cvtColor(right, right_grey, cv::COLOR_BGR2GRAY);
  PreparedPair pair;
  Timer rectify;
  std::tie(pair.left_grey, right_grey) = rig_->Rectify(left_grey, right_grey);
  pair.rectify_ms = rig_->rectifies() ? 1e3 * rectify.Seconds() : 0.0;
  pair.stereo = stereo_[slot]->Compute(pair.left_grey, right_grey, camera_.fx, rig_->baseline());
  return pair;
}

MapperFrameStats Mapper::Fuse(PreparedPair pair, const Transform& T_world_cam0) {
  if (!rig_) Fail("mapper: built for depth input (no stereo rig); use IntegrateDepth");
  MapperFrameStats stats;
  stats.rectify_ms = pair.rectify_ms;
  last_ = std::move(pair.stereo);
  stats.stereo_ms = last_.matcher_ms;  // the matcher's time already includes the features
  stats.confidence_ms = last_.confidence_ms;
  stats.depth_ms = last_.depth_ms;
  stats.pixels = last_.disparity.total();
  for (int v = 0; v < last_.disparity.rows; ++v) {
    const float* d = last_.disparity.ptr<float>(v);
    const float* z = last_.depth.ptr<float>(v);
    for (int u = 0; u < last_.disparity.cols; ++u) {
      stats.matched += !std::isnan(d[u]);
      stats.kept += !std::isnan(z[u]);
    }
  }
  DepthFrame frame;
  frame.depth = last_.depth;
  frame.confidence = last_.confidence;
  frame.intensity = pair.left_grey;
  const MapperFrameStats fused = IntegrateDepth(frame, T_world_cam0 * rig_->T_cam0_rect());
  stats.voxels_updated = fused.voxels_updated;
  stats.integration_ms = fused.integration_ms;
  stats.blocks_evicted = fused.blocks_evicted;
  stats.blocks_restored = fused.blocks_restored;
  return stats;
}

// The camera in the map's frame, the origin taken in double; the map's blocks must reach it and
// everything it sees. `origin` is the origin to use: the map's, or the one the first frame would
// fix (committed by the caller only once that frame has been fused, so a refused or failed first
// frame leaves the map as it was).
Transform Mapper::InMapFrame(const Transform& T_world_cam, MapOrigin& origin) const {
  origin = origin_;
  if (!origin_fixed_) {
    // No survey lies this far out (the Earth's radius is 6.4e6 m): such a pose is a fault of its
    // source, and an origin taken from it would put every later frame out of the map's reach.
    constexpr double kMaxWorldCoordinate = 1e8;  // metres
    const Eigen::Vector3d p = T_world_cam.translation();
    if (!(p.cwiseAbs().maxCoeff() <= kMaxWorldCoordinate))
      Fail("T_world_cam: the first camera lies at ({}, {}, {}) m, beyond {} m of the world origin where no survey "
           "lies; the map's origin is not taken from it",
           p.x(), p.y(), p.z(), kMaxWorldCoordinate);
    origin = OriginForFirstCamera(p, layer_.geometry().block_size());
  }
  Transform T_map_cam = T_world_cam;
  T_map_cam.translation() -= origin.vector();
  const Eigen::Vector3d eye = T_map_cam.translation();
  const double reach = layer_.geometry().Reach() - options_.tsdf.max_depth - options_.tsdf.TruncationDistance();
  if (!(eye.cwiseAbs().maxCoeff() < reach))
    Fail("mapper.origin ({}, {}, {}): a camera lies farther from it than a map of {} m voxels reaches ({:.0f} m "
         "from its origin): the camera at ({:.1f}, {:.1f}, {:.1f}) m; set --map-origin near the survey, or leave the "
         "origin automatic", origin.x, origin.y, origin.z, layer_.geometry().voxel_size(), reach,
         T_world_cam.translation().x(), T_world_cam.translation().y(), T_world_cam.translation().z());
  return T_map_cam;
}

MapperFrameStats Mapper::IntegrateDepth(DepthFrame frame, const Transform& T_world_cam) {
  frame.camera = camera_;
  MapOrigin origin;
  frame.T_world_cam = InMapFrame(T_world_cam, origin);  // the integrator's world is the map's frame
  MapperFrameStats stats;
  stats.pixels = frame.depth.total();
  const Eigen::Vector3d eye = frame.T_world_cam.translation();
  const double radius = spill_ ? EvictionRadius() : 0.0;
  const double block = layer_.geometry().block_size();
  auto distance = [&](const BlockIndex& b) {
    return (Eigen::Vector3d((b.x + 0.5) * block, (b.y + 0.5) * block, (b.z + 0.5) * block) - eye).norm();
  };
  Timer timer;
  if (spill_ && !spill_->empty())
    for (const BlockIndex& b : spill_->Indices())
      if (distance(b) <= radius && spill_->Restore(layer_, b)) ++stats.blocks_restored;
  stats.voxels_updated = integrator_->Integrate(frame, layer_).voxels_updated;
  origin_ = origin;  // fixed by the first frame fused, not by one refused
  origin_fixed_ = true;
  peak_resident_mb_ = std::max(peak_resident_mb_, resident_mb());
  if (spill_ && resident_mb() > options_.max_memory_mb) {
    for (const BlockIndex& b : layer_.SortedIndices())
      if (distance(b) > radius) {
        spill_->Evict(layer_, b);
        ++stats.blocks_evicted;
      }
  }
  stats.integration_ms = 1e3 * timer.Seconds();
  return stats;
}

void Mapper::EnableEviction(const std::string& spill_path) {
  if (!(options_.max_memory_mb > 0)) Fail("mapper.max_memory_mb: eviction needs a cap in MiB, got {}", options_.max_memory_mb);
  if (options_.esdf.enabled) Fail("mapper.max_memory_mb: eviction keeps the TSDF under the cap, not the ESDF; turn the ESDF off");
  spill_ = std::make_unique<BlockSpill<TsdfVoxel, TsdfBlockSummary>>(spill_path);
}

double Mapper::EvictionRadius() const {
  const double diagonal = std::sqrt(3.0) * layer_.geometry().block_size();
  return options_.tsdf.max_depth + options_.tsdf.TruncationDistance() + 2.0 * diagonal;
}

std::size_t Mapper::spilled_blocks() const { return spill_ ? spill_->size() : 0; }

double Mapper::resident_mb() const {
  return layer_.size() * double(layer_.geometry().voxels_per_block()) * TsdfLayer::BytesPerVoxel() / (1024.0 * 1024.0);
}

void Mapper::RestoreAll() {
  if (!spill_) return;
  for (const BlockIndex& b : spill_->Indices()) spill_->Restore(layer_, b);
}

double Mapper::UpdateEsdf() {
  if (!options_.esdf.enabled) Fail("mapper.esdf.enabled: the ESDF is off; enable it to build one");
  Timer timer;
  EsdfIntegrator(options_.esdf).Update(layer_, esdf_);
  return 1e3 * timer.Seconds();
}

double Mapper::RebuildEsdf() {
  if (!options_.esdf.enabled) Fail("mapper.esdf.enabled: the ESDF is off; enable it to build one");
  Timer timer;
  EsdfIntegrator(options_.esdf).UpdateAll(layer_, esdf_);
  return 1e3 * timer.Seconds();
}

double Mapper::UpdateMesh() {
  Timer timer;
  mesher_.Update(layer_);
  return 1e3 * timer.Seconds();
}

void Mapper::SaveMap(const std::string& path, int64_t frames, double last_time) {
  RestoreAll();
  MapFileInfo info;
  info.tsdf = options_.tsdf;
  info.esdf = options_.esdf;
  info.frames = frames;
  info.last_time = last_time;
  info.origin = origin_;
  confmap::SaveMap(path, layer_, options_.esdf.enabled ? &esdf_ : nullptr, info);
}

MapFileInfo Mapper::LoadMap(const std::string& path) {
  LoadedMap map = confmap::LoadMap(path);
  if (spill_) spill_ = std::make_unique<BlockSpill<TsdfVoxel, TsdfBlockSummary>>(spill_->path());  // the old blocks go
  const GridGeometry& mine = layer_.geometry();
  const GridGeometry& theirs = map.tsdf.geometry();
  if (theirs.voxel_size() != mine.voxel_size() || theirs.voxels_per_side() != mine.voxels_per_side())
    Fail("{}: voxel size {} m and {} voxels per block side differ from this run's {} m and {} "
         "(mapper.tsdf.voxel_size, voxels_per_side)",
         path, theirs.voxel_size(), theirs.voxels_per_side(), mine.voxel_size(), mine.voxels_per_side());
  if (!options_.origin.automatic && map.info.origin != origin_)
    Fail("{}: the map's origin ({}, {}, {}) differs from mapper.origin ({}, {}, {}); a map keeps its origin", path,
         map.info.origin.x, map.info.origin.y, map.info.origin.z, origin_.x, origin_.y, origin_.z);
  origin_ = map.info.origin;
  origin_fixed_ = true;
  layer_ = std::move(map.tsdf);
  esdf_ = EsdfLayer(layer_.geometry());
  if (options_.esdf.enabled) {
    if (map.esdf) esdf_ = std::move(*map.esdf);
    else EsdfIntegrator(options_.esdf).UpdateAll(layer_, esdf_);  // a map saved without one
    layer_.TakeChanged(ChangeConsumer::kEsdf);
  }
  mesher_ = IncrementalMesher(options_.mesh);
  return map.info;
}

Mesh Mapper::mesh() const {
  Mesh mesh = mesher_.Assemble();
  mesh.origin = origin_.vector();
  return mesh;
}

Mesh Mapper::ExtractMesh() { return ExtractMesh(options_.mesh); }
Mesh Mapper::ExtractMesh(const MeshOptions& options) {
  RestoreAll();
  Mesh mesh = confmap::ExtractMesh(layer_, options);
  mesh.origin = origin_.vector();
  return mesh;
}
PointCloud Mapper::SurfaceVoxels() { return SurfaceVoxels(options_.mesh); }
PointCloud Mapper::SurfaceVoxels(const MeshOptions& options) {
  RestoreAll();
  PointCloud cloud = ExtractSurfaceVoxels(layer_, options);
  cloud.origin = origin_.vector();
  return cloud;
}

}  // namespace confmap
