// confmap.Mapper: one Mapper behind a lock, for the bindings (mapper.cc) and the view planner
// (planner.cc) that borrows its map. Owns: what Python hands the Mapper and gets back from it, and
// the serialising of calls from several Python threads. Does not own: mapping (pipeline/).
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "confmap/esdf/esdf_query.h"
#include "confmap/pipeline/depth_input.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/stereo/calibration.h"
#include "python/src/common.h"

namespace confmap::python {

// Mapper options from None, a dict or a YAML file: the `mapper` keys (stereo, tsdf, mesh, esdf,
// threads), or a whole `confmap run` config.yaml whose `mapper` section is taken. Either may name a
// `preset` at the top, applied before the other keys; none means realtime.
MapperOptions MapperOptionsFrom(const py::object& object);
// A frame's stage times and pixel counts as the dict integrate returns.
py::dict StatsDict(const MapperFrameStats& s, double total_ms);
double MsSince(std::chrono::steady_clock::time_point start);
// Colour images as numpy holds them: RGB unless `bgr` (OpenCV's order).
cv::Mat Grey(const cv::Mat& image, bool bgr);
// (width, height) in pixels, or None: an empty size (the calibration's own).
cv::Size ImageSizeFrom(const py::object& object);

// One Mapper and the lock that serialises calls on it from several Python threads (the GIL is
// released while it works, so two threads could otherwise reach the same map at once).
class PyMapper {
 public:
  PyMapper(const py::object& options, const py::object& camera, const py::object& baseline,
           const py::object& calibration, const py::object& image_size) {
    const MapperOptions o = MapperOptionsFrom(options);
    if (!calibration.is_none()) {
      if (!camera.is_none() || !baseline.is_none())
        ArgumentError("calibration", "give either a calibration file or camera and baseline, not both");
      mapper_ = std::make_unique<Mapper>(o, LoadStereoCalibration(PathOf(calibration, "calibration")),
                                         ImageSizeFrom(image_size));
      return;
    }
    if (camera.is_none()) ArgumentError("camera", "give a camera (and a baseline for stereo) or a calibration file");
    const PinholeCamera cam = CameraFrom(camera, "camera");
    if (baseline.is_none()) {
      mapper_ = std::make_unique<Mapper>(o, cam);
      return;
    }
    double b = 0;
    try {
      b = py::float_(baseline).cast<double>();
    } catch (const py::error_already_set&) {
      ArgumentError("baseline", "expected a number of metres or None, got " + Describe(baseline));
    }
    if (!(std::isfinite(b) && b > 0)) ArgumentError("baseline", fmt::format("must be positive metres, got {}", b));
    mapper_ = std::make_unique<Mapper>(o, StereoRig::Rectified(cam, b));
  }

  py::dict Integrate(const py::object& left, const py::object& right, const py::object& pose, bool bgr) {
    if (!mapper_->rig()) Fail("Mapper: built for depth input (no baseline); use integrate_depth or give a baseline");
    const cv::Size size = mapper_->rig()->size();
    const cv::Mat l = ImageView(left, "left", CV_8U, true, size.height, size.width);
    const cv::Mat r = ImageView(right, "right", CV_8U, true, size.height, size.width);
    const Transform T = RigidPose(pose, "T_world_cam");
    MapperFrameStats stats;
    double total_ms = 0;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      const auto start = std::chrono::steady_clock::now();
      stats = mapper_->Integrate(Grey(l, bgr), Grey(r, bgr), T);
      total_ms = MsSince(start);
      Record(stats, total_ms);
    }
    return StatsDict(stats, total_ms);
  }

  py::dict IntegrateDepth(const py::object& depth, const py::object& pose, const py::object& confidence,
                          const py::object& intensity) {
    const PinholeCamera& cam = mapper_->camera();
    DepthFrame frame;
    frame.depth = ImageView(depth, "depth", CV_32F, false, cam.height, cam.width);
    DepthInputCounts counts;
    if (!confidence.is_none()) {
      // As a bag's confidence: clamped to [0, 1] and counted, NaN taken as 0 (depth_input.h), so a
      // confidence of 5 cannot weigh a pixel five times.
      frame.confidence = ConfidenceToUnit(ImageView(confidence, "confidence", CV_32F, false, cam.height, cam.width),
                                          ConfidenceConvention::kUnit, "confidence", counts);
    }
    if (!intensity.is_none()) frame.intensity = ImageView(intensity, "intensity", CV_8U, false, cam.height, cam.width);
    const Transform T = RigidPose(pose, "T_world_cam");
    MapperFrameStats stats;
    double total_ms = 0;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      const auto start = std::chrono::steady_clock::now();
      stats = mapper_->IntegrateDepth(frame, T);
      total_ms = MsSince(start);
      Record(stats, total_ms);
    }
    py::dict out = StatsDict(stats, total_ms);
    out["out_of_range_confidence"] = counts.out_of_range_confidence;
    out["invalid_confidence"] = counts.invalid_confidence_pixels;
    return out;
  }

  void Save(const std::string& path) {
    const auto frames = static_cast<int64_t>(Frames());
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    mapper_->SaveMap(path, frames, 0.0);
  }

  py::dict Load(const std::string& path) {
    MapFileInfo info;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      info = mapper_->LoadMap(path);
    }
    py::dict out;
    out["frames"] = info.frames;
    out["origin"] = py::make_tuple(info.origin.x, info.origin.y, info.origin.z);
    out["blocks"] = mapper_->tsdf().size();
    return out;
  }

  double UpdateEsdf(bool full) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    return full ? mapper_->RebuildEsdf() : mapper_->UpdateEsdf();
  }

  py::dict ExtractMesh(const py::object& overrides) {
    MeshOptions options = mapper_->options().mesh;
    ReadOptions(overrides, "options", options);
    Mesh mesh;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      mesh = mapper_->ExtractMesh(options);
    }
    return MeshDict(std::move(mesh));
  }

  py::dict SurfaceVoxels(const py::object& overrides) {
    MeshOptions options = mapper_->options().mesh;
    ReadOptions(overrides, "options", options);
    PointCloud cloud;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      cloud = mapper_->SurfaceVoxels(options);
    }
    return CloudDict(std::move(cloud));
  }

  // Samples of the ESDF at the points, in their order.
  std::vector<EsdfSample> Query(const py::object& points) {
    if (!mapper_->options().esdf.enabled)
      Fail("options.esdf.enabled: the ESDF is off; create the Mapper with {{'esdf': {{'enabled': True}}}}");
    const std::vector<Eigen::Vector3f> p = Points(points, "points", mapper_->origin().vector());
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    return QueryEsdf(mapper_->esdf(), &mapper_->tsdf(), p, mapper_->options().esdf.threads);
  }

  py::dict LastStereo() {
    if (!mapper_->rig()) Fail("Mapper: a depth mapper has no stereo output");
    std::lock_guard<std::mutex> lock(mutex_);
    const StereoFrame& s = mapper_->last_stereo();
    py::dict out;
    out["disparity"] = MatView(s.disparity.clone());
    out["confidence"] = MatView(s.confidence.clone());
    out["depth"] = MatView(s.depth.clone());
    return out;
  }

  py::object Stats() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (history_.empty()) return py::none();
    return StatsDict(history_.back().first, history_.back().second);
  }
  py::list History() {
    std::lock_guard<std::mutex> lock(mutex_);
    py::list out;
    for (const auto& [s, ms] : history_) out.append(StatsDict(s, ms));
    return out;
  }
  std::size_t Frames() {
    std::lock_guard<std::mutex> lock(mutex_);
    return history_.size();
  }
  std::size_t Blocks() {
    std::lock_guard<std::mutex> lock(mutex_);
    return mapper_->tsdf().size();
  }
  const Mapper& mapper() const { return *mapper_; }
  // Runs f(mapper) under the Mapper's lock, without the GIL (f must not touch Python objects).
  template <class F>
  void Locked(F&& f) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    f(*mapper_);
  }
  py::object baseline() const {
    return mapper_->rig() ? py::object(py::float_(mapper_->rig()->baseline())) : py::object(py::none());
  }

 private:
  void Record(const MapperFrameStats& s, double total_ms) { history_.emplace_back(s, total_ms); }

  std::unique_ptr<Mapper> mapper_;
  std::mutex mutex_;
  std::vector<std::pair<MapperFrameStats, double>> history_;
};


// The bindings of the Mapper (mapper.cc): its construction and input, its outputs, its ESDF
// queries and its state; the camera type, the stereo stage and the default options beside it.
void BindCamera(py::module_& m);
py::class_<PyMapper> BindMapperInput(py::module_& m);
void BindMapperOutputs(py::class_<PyMapper>& mapper);
void BindMapperEsdfQueries(py::class_<PyMapper>& mapper);
void BindMapperState(py::class_<PyMapper>& mapper);
void BindStereoAndOptions(py::module_& m);

}  // namespace confmap::python
