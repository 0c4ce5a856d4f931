#include "confmap/jobs/dataset_run.h"

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <optional>
#include <tuple>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "confmap/core/error.h"
#include "confmap/pipeline/map_memory.h"
#include "confmap/core/options.h"
#include "confmap/core/progress.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_query.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/core/atomic_file.h"
#include "confmap/io/euroc.h"
#include "confmap/io/ply.h"
#include "confmap/io/tum.h"
#include "confmap/jobs/view_outputs.h"
#include "confmap/stereo/calibration.h"
#include "confmap/viz/esdf_slice.h"
#include "confmap/viz/map_render.h"

namespace confmap {
namespace {

cv::Mat ReadGrey(const std::string& path) {
  std::error_code ec;
  // Checked first so that OpenCV prints no warning of its own for a missing file.
  if (!std::filesystem::is_regular_file(path, ec)) Fail("{}: cannot read image (no such file)", path);
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) Fail("{}: cannot read image", path);
  return image;
}

// A PNG's size from its IHDR chunk (bytes 16–23, big-endian), without decoding it; none for
// anything else.
std::optional<cv::Size> PngSize(const std::string& path) {
  unsigned char head[24] = {};
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(head), sizeof(head))) return std::nullopt;
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(head, kSignature, 8) != 0 || std::memcmp(head + 12, "IHDR", 4) != 0) return std::nullopt;
  auto be32 = [&](int at) {
    return static_cast<uint32_t>(head[at]) << 24 | static_cast<uint32_t>(head[at + 1]) << 16 |
           static_cast<uint32_t>(head[at + 2]) << 8 | static_cast<uint32_t>(head[at + 3]);
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w > static_cast<uint32_t>(INT32_MAX) || h > static_cast<uint32_t>(INT32_MAX)) return cv::Size(-1, -1);
  return cv::Size(static_cast<int>(w), static_cast<int>(h));
}

cv::Mat ReadGrey(const std::string& path, const cv::Size& size, const std::string& calibration) {
  // A PNG of the wrong size is refused from its header: a 30000×30000 image would otherwise be
  // decoded (900 MB) before it could be refused.
  if (const std::optional<cv::Size> header = PngSize(path); header && *header != size)
    Fail("{}: image is {}x{}, {} says {}x{}", path, header->width, header->height, calibration, size.width, size.height);
  cv::Mat image = ReadGrey(path);
  if (image.size() != size)
    Fail("{}: image is {}x{}, {} says {}x{}", path, image.cols, image.rows, calibration, size.width, size.height);
  return image;
}

// Every n-th frame, at most max_frames of them.
std::vector<const EurocFrame*> SelectFrames(const EurocDataset& data, const RunOptions& options) {
  std::vector<const EurocFrame*> frames;
  for (std::size_t i = 0; i < data.frames.size(); i += options.frame_step) {
    if (options.max_frames > 0 && static_cast<int>(frames.size()) >= options.max_frames) break;
    frames.push_back(&data.frames[i]);
  }
  return frames;
}

// T_world_cam0 of every frame, all checked before anything is written. EuRoC's ground truth is the
// body (IMU) pose: T_world_cam0 = T_world_body · T_cam0_imu⁻¹.
std::vector<Transform> Cam0Poses(const EurocDataset& data, const StereoCalibration& calibration, const RunOptions& options,
                                 const std::vector<const EurocFrame*>& frames) {
  std::vector<StampedPose> trajectory;
  std::string pose_source = data.root + "/mav0/state_groundtruth_estimate0/data.csv";
  if (!options.poses.empty()) {
    trajectory = ReadTumTrajectory(options.poses);
    pose_source = options.poses;
  } else if (data.ground_truth_body.empty()) {
    Fail("{}: no ground truth (mav0/state_groundtruth_estimate0/data.csv); give a trajectory with --poses", data.root);
  } else if (!calibration.T_cam0_imu) {
    Fail("{}: gives no camera-to-IMU transform (T_cam_imu), which the body-frame ground truth of {} needs; add it "
         "or give cam0 poses with --poses",
         calibration.source, data.root);
  } else {
    const Transform T_imu_cam0 = calibration.T_cam0_imu->inverse();
    for (const StampedPose& p : data.ground_truth_body) trajectory.push_back({p.time, p.T_world_frame * T_imu_cam0});
  }
  std::vector<Transform> poses;
  for (const EurocFrame* f : frames) poses.push_back(InterpolatePose(trajectory, f->stamp_ns * 1e-9, pose_source, 1e-3));
  return poses;
}

// Stage times and pixel counts summed over the frames.
struct LoopTotals {
  double rectify_ms = 0, stereo_ms = 0, confidence_ms = 0, depth_ms = 0, integration_ms = 0;
  std::size_t pixels = 0, matched = 0, kept = 0;
  std::size_t blocks_evicted = 0, blocks_restored = 0;
  double loop_s = 0;

  void Add(const MapperFrameStats& s) {
    rectify_ms += s.rectify_ms;
    stereo_ms += s.stereo_ms;
    confidence_ms += s.confidence_ms;
    depth_ms += s.depth_ms;
    integration_ms += s.integration_ms;
    pixels += s.pixels;
    matched += s.matched;
    kept += s.kept;
    blocks_evicted += s.blocks_evicted;
    blocks_restored += s.blocks_restored;
  }
};

// The sequence's prepared pairs from `first` on, in order. Frames are read one ahead on a reader
// thread (so the reads stay in order and one at a time); with k frames in flight the stereo of
// the next k − 1 frames runs on worker threads, each with its own matcher slot, while the caller
// fuses the current one. Frame i uses slot i mod k: it is taken before frame i + k is launched,
// so no slot serves two frames at once.
class PreparedFrames {
 public:
  PreparedFrames(Mapper& mapper, const StereoSequence& sequence, std::size_t first, std::size_t in_flight)
      : mapper_(mapper), sequence_(sequence), n_(sequence.T_world_cam0.size()), in_flight_(in_flight), next_(first) {
    mapper_.SetStereoSlots(in_flight_);
    if (next_ < n_) StartRead(next_);
  }

  // The next frame's pair; rethrows what reading or matching it threw.
  Mapper::PreparedPair Next() {
    while (next_ < n_ && queue_.size() < in_flight_) Launch();
    Mapper::PreparedPair pair = queue_.front().get();
    queue_.pop_front();
    return pair;
  }

 private:
  void StartRead(std::size_t i) {
    read_ahead_ = std::async(std::launch::async, [this, i] {
      std::pair<cv::Mat, cv::Mat> pair;
      sequence_.read(i, pair.first, pair.second);
      return pair;
    });
  }

  void Launch() {
    cv::Mat left, right;
    try {
      std::tie(left, right) = read_ahead_.get();
    } catch (...) {
      // A frame that cannot be read fails the run when its turn comes, after the frames before it
      // (and their checkpoints); nothing after it is read.
      std::promise<Mapper::PreparedPair> failed;
      failed.set_exception(std::current_exception());
      queue_.push_back(failed.get_future());
      next_ = n_;
      return;
    }
    if (next_ + 1 < n_) StartRead(next_ + 1);
    const std::size_t slot = next_ % in_flight_;
    auto prepare = [this, left, right, slot] { return mapper_.Prepare(left, right, slot); };
    queue_.push_back(std::async(in_flight_ == 1 ? std::launch::deferred : std::launch::async, prepare));
    ++next_;
  }

  Mapper& mapper_;
  const StereoSequence& sequence_;
  const std::size_t n_, in_flight_;
  std::size_t next_;
  std::deque<std::future<Mapper::PreparedPair>> queue_;
  std::future<std::pair<cv::Mat, cv::Mat>> read_ahead_;
};

// Fuses frames first..n−1 in order (so the map is the one a serial loop makes); after_frame(i)
// runs after each (checkpoints).
LoopTotals FuseFrames(Mapper& mapper, const StereoSequence& sequence, std::size_t first, int frames_in_flight,
                      const std::function<void(std::size_t)>& after_frame) {
  LoopTotals totals;
  const std::size_t n = sequence.T_world_cam0.size();
  PreparedFrames frames(mapper, sequence, first, static_cast<std::size_t>(std::max(frames_in_flight, 1)));
  ProgressLine progress("run", n - first);
  Timer wall;
  for (std::size_t i = first; i < n; ++i) {
    const MapperFrameStats s = mapper.Fuse(frames.Next(), sequence.T_world_cam0[i]);
    totals.Add(s);
    std::string memory;
    if (mapper.spilled_blocks() > 0)
      memory = fmt::format(", map {:.0f} MiB in memory, {} blocks spilled", mapper.resident_mb(), mapper.spilled_blocks());
    progress.Update(i + 1 - first, fmt::format("stereo {:.0f} ms, confidence {:.0f} ms, integration {:.0f} ms{}", s.stereo_ms,
                                               s.confidence_ms, s.integration_ms, memory));
    if (after_frame) after_frame(i);
  }
  progress.Finish();
  totals.loop_s = wall.Seconds();
  return totals;
}

// What the map is scored and written as: the thresholded mesh and voxels, and every observed voxel.
struct MapOutputs {
  Mesh mesh;                // grey, the mesh options' thresholds
  double mesh_ms = 0;
  PointCloud voxels;        // confidence-coloured, the same thresholds
  MeshOptions all;          // every observed voxel (the plain struct's min_weight, no confidence cut)
  PointCloud all_voxels;
};

MapOutputs ExtractOutputs(Mapper& mapper, const MeshOptions& mesh_options) {
  mapper.RestoreAll();  // the whole map, spilled blocks included
  MapOutputs out;
  Timer mesh_timer;
  MeshOptions grey = mesh_options;
  grey.color = MeshColor::kGrey;
  out.mesh = mapper.ExtractMesh(grey);
  out.mesh_ms = 1e3 * mesh_timer.Seconds();
  MeshOptions coloured = mesh_options;
  coloured.color = MeshColor::kConfidence;
  out.voxels = mapper.SurfaceVoxels(coloured);
  // The mesh thresholds trade completeness for accuracy and keep only voxels the confidence already
  // trusts, so the map is also scored without them.
  out.all = grey;
  out.all.min_weight = MeshOptions().min_weight;
  out.all.min_confidence = 0.0f;
  out.all_voxels = mapper.SurfaceVoxels(out.all);
  return out;
}

// Accuracy, completeness and confidence quality against the data set's ground-truth mesh.
void ScoreAgainstTruth(Mapper& mapper, const MapOutputs& map, const std::string& truth_path,
                       const EvaluationOptions& evaluation, nlohmann::json& metrics) {
  Mesh truth = ReadPlyMesh(truth_path);
  MoveOrigin(truth, mapper.origin().vector());  // the map's frame, where the voxels below are
  const MeshAccuracy acc = EvaluateMesh(map.mesh, truth, evaluation.tolerance, evaluation.sample_spacing);
  metrics["ground_truth_mesh"] = truth_path;
  metrics["accuracy_mean_m"] = acc.mean;
  metrics["accuracy_rmse_m"] = acc.rmse;
  metrics["accuracy_p90_m"] = acc.p90;
  metrics["completeness"] = acc.completeness;
  metrics["completeness_tolerance_m"] = acc.tolerance;
  const MeshAccuracy acc_all = EvaluateMesh(mapper.ExtractMesh(map.all), truth, evaluation.tolerance, evaluation.sample_spacing);
  metrics["accuracy_mean_m_unthresholded"] = acc_all.mean;
  metrics["accuracy_rmse_m_unthresholded"] = acc_all.rmse;
  metrics["accuracy_p90_m_unthresholded"] = acc_all.p90;
  metrics["completeness_unthresholded"] = acc_all.completeness;
  const MeshDistance to_truth(truth, 1.0, 0.1);
  auto confidence_quality = [&](const PointCloud& cloud, const std::string& suffix) {
    if (cloud.points.empty()) return false;
    const Sparsification s = MapConfidenceQuality(cloud.points, cloud.properties[2].values, cloud.properties[0].values, to_truth);
    metrics["map_confidence_auc" + suffix] = s.auc;
    metrics["map_confidence_auc" + suffix + "_optimal"] = s.auc_optimal;
    metrics["map_confidence_auc" + suffix + "_random"] = s.auc_random;
    if (suffix.empty()) {
      std::vector<double> fractions;
      for (std::size_t i = 1; i <= s.curve.size(); ++i) fractions.push_back(double(i) / s.curve.size());
      metrics["map_confidence_sparsification"] = {{"fractions", fractions}, {"curve", s.curve}, {"optimal", s.curve_optimal}};
    }
    return true;
  };
  if (!confidence_quality(map.voxels, ""))
    spdlog::warn("the map has no surface voxels above the mesh thresholds: no confidence quality to report");
  confidence_quality(map.all_voxels, "_all");
}

// Checks the map's memory estimate against mapper.max_memory_mb; true when eviction is to be on.
// A cap without the ESDF turns eviction on: then only the blocks near the camera must fit, and the
// check is on one view's map; otherwise on the whole path's.
bool CheckMemory(const Mapper& mapper, const StereoSequence& sequence, const RunOptions& options, nlohmann::json& metrics) {
  const TsdfOptions& tsdf = mapper.options().tsdf;
  const bool evict = options.mapper.max_memory_mb > 0 && !options.mapper.esdf.enabled;
  const std::vector<Transform> one_view(sequence.T_world_cam0.begin(), sequence.T_world_cam0.begin() + 1);
  const MapMemoryEstimate memory = EstimateMapMemory(tsdf, tsdf.allocate_free_space, options.mapper.esdf.enabled,
                                                     mapper.camera(), evict ? one_view : sequence.T_world_cam0);
  CheckMapMemory(memory, tsdf, options.mapper.max_memory_mb, "mapper.max_memory_mb / --max-memory-mb");
  metrics["map_memory_estimate_mb"] = memory.megabytes;
  return evict;
}

// Where a run continues: the first frame to fuse and the frames the loaded map already holds.
struct ResumePoint {
  std::size_t first = 0;
  int64_t frames_before = 0;
  double last_time = 0;  // of the loaded map's last frame
};

// Loads options.resume (if any) into the mapper; the frames up to its last stamp are skipped.
ResumePoint Resume(Mapper& mapper, const StereoSequence& sequence, const RunOptions& options, nlohmann::json& metrics) {
  ResumePoint point;
  if (options.resume.empty()) return point;
  const MapFileInfo saved = mapper.LoadMap(options.resume);
  while (point.first < sequence.times.size() && sequence.times[point.first] <= saved.last_time + 1e-9) ++point.first;
  point.frames_before = saved.frames;
  point.last_time = saved.last_time;
  metrics["resumed"] = {{"map", options.resume}, {"frames_in_map", saved.frames}, {"frames_skipped", point.first}};
  spdlog::info("run: resuming {} ({} frames fused); {} of {} frames left", options.resume, saved.frames,
               sequence.times.size() - point.first, sequence.times.size());
  return point;
}

// The loop's speed, stage times, filtering, map size and memory figures.
void AddLoopMetrics(const Mapper& mapper, const MapOutputs& map, const LoopTotals& t, std::size_t frames, double esdf_ms,
                    const RunOptions& options, bool evict, nlohmann::json& metrics) {
  const std::size_t n = std::max<std::size_t>(1, frames);
  metrics.update({
      {"frames", frames},
      {"fps", frames / std::max(t.loop_s, 1e-9)},
      {"stage_ms",
       {{"rectify", t.rectify_ms / n}, {"stereo", t.stereo_ms / n}, {"confidence", t.confidence_ms / n},
        {"depth", t.depth_ms / n}, {"integration", t.integration_ms / n}, {"mesh", map.mesh_ms}, {"esdf", esdf_ms}}},
      {"filtering",
       {{"pixels", t.pixels}, {"matched", t.matched}, {"kept_after_confidence_and_range", t.kept},
        {"matched_share", t.pixels ? double(t.matched) / t.pixels : 0.0},
        {"kept_share", t.pixels ? double(t.kept) / t.pixels : 0.0}}},
      {"map", {{"blocks", mapper.tsdf().size()}, {"mesh_vertices", map.mesh.vertices.size()},
               {"mesh_triangles", map.mesh.triangles.size()}, {"surface_voxels", map.voxels.points.size()},
               {"surface_voxels_all", map.all_voxels.points.size()}}},
      {"peak_rss_mb", PeakRssMb()},
      {"map_origin", {mapper.origin().x, mapper.origin().y, mapper.origin().z}},
      {"bytes_per_voxel", TsdfLayer::BytesPerVoxel()},
      {"memory",
       {{"max_memory_mb", options.mapper.max_memory_mb}, {"eviction", evict},
        {"peak_voxels_mb", mapper.peak_resident_mb()}, {"blocks_evicted", t.blocks_evicted},
        {"blocks_restored", t.blocks_restored}}}});
  double mean_confidence = 0;
  for (float c : map.voxels.properties[0].values) mean_confidence += c;
  metrics["mean_voxel_confidence"] = map.voxels.points.empty() ? 0.0 : mean_confidence / map.voxels.points.size();
}

// The page a run writes: its map, camera path, ESDF slice and figures.
ViewData RunView(Mapper& mapper, const MapOutputs& map, const StereoSequence& sequence, const RunOptions& options,
                 const std::string& out_dir, const nlohmann::json& metrics) {
  ViewData view;
  view.title = std::filesystem::path(out_dir).lexically_normal().filename().string();
  // Every observed surface, not only what the mesh thresholds keep: the page's slider thresholds.
  view.mesh = mapper.ExtractMesh(map.all);
  view.voxels = map.all_voxels;
  for (const Transform& T_world_cam0 : sequence.T_world_cam0)
    view.trajectory.push_back((T_world_cam0.translation() - mapper.origin().vector()).cast<float>());
  if (options.mapper.esdf.enabled) {
    view.esdf_slice = SampleEsdfSlice(mapper.esdf(), options.mapper.esdf.slice_height);
    view.esdf_max_distance = options.mapper.esdf.max_distance;
  }
  view.voxel_size = options.mapper.tsdf.voxel_size;
  view.confidence_min = options.mapper.mesh.confidence_min;
  view.confidence_max = options.mapper.mesh.confidence_max;
  view.metrics = metrics;
  view.sparsification = SparsificationFromMetrics(metrics);
  return view;
}

// The camera path as a TUM trajectory (cam0 in the world), for evo and `confmap view`.
void WriteTrajectory(const std::string& path, const StereoSequence& sequence) {
  std::vector<StampedPose> poses;
  for (std::size_t i = 0; i < sequence.T_world_cam0.size(); ++i) poses.push_back({sequence.times[i], sequence.T_world_cam0[i]});
  WriteTumTrajectory(path, poses);
}

// The run's files; config.yaml and then metrics.json last, so a folder with metrics.json is complete.
void WriteOutputs(Mapper& mapper, const MapOutputs& map, const StereoSequence& sequence, const RunOptions& options,
                  const std::string& out_dir, double esdf_ms, nlohmann::json& metrics) {
  EnsureDirectory(out_dir);
  WritePly(out_dir + "/mesh.ply", map.mesh);
  WriteConfidenceGlb(out_dir + "/mesh.glb", map.mesh, options.mapper.mesh.confidence_min, options.mapper.mesh.confidence_max);
  WritePly(out_dir + "/surface_voxels.ply", map.voxels);
  const MeshOptions& scale = options.mapper.mesh;
  WritePictures(out_dir, map.mesh, map.voxels, SparsificationFromMetrics(metrics),
                {options.render_width, scale.confidence_min, scale.confidence_max});
  if (options.mapper.esdf.enabled) {
    PointCloud esdf_cloud = ExtractEsdfCloud(mapper.esdf());
    esdf_cloud.origin = mapper.origin().vector();
    metrics["esdf_s"] = 1e-3 * esdf_ms;
    metrics["esdf_voxels"] = esdf_cloud.points.size();
    WritePly(out_dir + "/esdf.ply", esdf_cloud);
    WritePng(out_dir + "/esdf_slice.png", RenderEsdfSlice(mapper.esdf(), {options.mapper.esdf.slice_height,
                                                                          options.mapper.esdf.max_distance, 4}));
  } else {
    RemoveStaleOutputs(out_dir, {"esdf.ply", "esdf_slice.png"});
  }
  WriteTrajectory(out_dir + "/trajectory.txt", sequence);
  if (!WriteView(out_dir, RunView(mapper, map, sequence, options, out_dir, metrics))) RemoveStaleOutputs(out_dir, {"view.html"});
  RunOptions effective = options;
  effective.mapper.tsdf.allocate_free_space = mapper.options().tsdf.allocate_free_space;
  WriteTextFileAtomically(out_dir + "/config.yaml", PresetYamlLine(options.preset) + OptionsToYaml(effective));
  WriteTextFileAtomically(out_dir + "/metrics.json", metrics.dump(2) + "\n");
}

// Creates the file's folder and makes sure a file can be written there.
void CheckWritable(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::absolute(path).parent_path();
  EnsureDirectory(parent.string());
  if (std::filesystem::is_directory(path)) Fail("{}: is a folder; give a file name for the map", path);
  const std::string probe = path + ".tmp-probe";
  std::ofstream test(probe);
  if (!test) Fail("{}: cannot write there: {}", path, std::strerror(errno));
  test.close();
  std::filesystem::remove(probe);
}

}  // namespace

void RunOptions::Validate() const {
  if (max_frames < 0) Fail("max_frames: must be 0 (all) or positive, got {}", max_frames);
  if (frame_step < 1) Fail("frame_step: must be at least 1, got {}", frame_step);
  if (render_width < 64 || render_width > 16384) Fail("render_width: must be in [64, 16384], got {}", render_width);
  if (checkpoint_every < 0) Fail("checkpoint_every: must be 0 (only at the end) or positive, got {}", checkpoint_every);
  if (checkpoint_every > 0 && save_map.empty()) Fail("checkpoint_every: needs save_map (--save-map) to write to");
  if (frames_in_flight < 1 || frames_in_flight > 8)
    Fail("frames_in_flight: must be in [1, 8], got {}", frames_in_flight);
  mapper.tsdf.Validate("mapper.tsdf");
  mapper.mesh.Validate("mapper.mesh");
  CheckPresetInputs(preset, mapper.stereo, "mapper.stereo.raft.weights");
  if (!(evaluation.tolerance > 0 && evaluation.tolerance <= kMaxEvaluationDistance))
    Fail("evaluation.tolerance: must be more than 0 and at most {} m, got {}", kMaxEvaluationDistance, evaluation.tolerance);
  if (!(evaluation.sample_spacing > 0)) Fail("evaluation.sample_spacing: must be positive, got {}", evaluation.sample_spacing);
}

nlohmann::json RunDataset(const RunOptions& options, const std::string& out_dir, PointCloud* surface_voxels) {
  if (options.dataset.empty()) Fail("--dataset: an EuRoC/ASL folder is required");
  options.Validate();
  const EurocDataset data = ReadEuroc(options.dataset);
  StereoSequence sequence;
  sequence.calibration = options.calib.empty() ? data.calibration : LoadStereoCalibration(options.calib);
  const std::vector<const EurocFrame*> frames = SelectFrames(data, options);
  sequence.T_world_cam0 = Cam0Poses(data, sequence.calibration, options, frames);
  for (const EurocFrame* f : frames) sequence.times.push_back(f->stamp_ns * 1e-9);
  sequence.size = sequence.calibration.cam0.size.empty() ? ReadGrey(frames.front()->left_path).size()
                                                         : sequence.calibration.cam0.size;
  const std::string source = sequence.calibration.source;
  const cv::Size size = sequence.size;
  sequence.read = [frames, source, size](std::size_t i, cv::Mat& left, cv::Mat& right) {
    left = ReadGrey(frames[i]->left_path, size, source);
    right = ReadGrey(frames[i]->right_path, size, source);
  };
  sequence.ground_truth_mesh = data.ground_truth_mesh;
  return MapSequence(sequence, options, out_dir, nlohmann::json::object(), surface_voxels);
}

nlohmann::json MapSequence(const StereoSequence& sequence, const RunOptions& options, const std::string& out_dir,
                           nlohmann::json metrics, PointCloud* surface_voxels) {
  options.Validate();
  if (sequence.T_world_cam0.empty()) Fail("run: no frames to map");
  Mapper mapper(options.mapper, sequence.calibration, sequence.size);
  const bool evict = CheckMemory(mapper, sequence, options, metrics);
  const OutputFolder folder(out_dir);  // before the first frame, not after the last
  if (evict) mapper.EnableEviction(out_dir + "/map.spill.tmp-" + std::to_string(::getpid()));
  std::optional<MapFileLock> map_lock;  // two runs given one --save-map would overwrite each other's checkpoints
  if (!options.save_map.empty()) {
    map_lock.emplace(options.save_map);
    CheckWritable(options.save_map);
  }
  const ResumePoint resume = Resume(mapper, sequence, options, metrics);
  const std::size_t first = resume.first;
  auto frames_fused = [&](std::size_t end) { return resume.frames_before + static_cast<int64_t>(end - first); };
  auto checkpoint = [&](std::size_t i) {
    const bool due = options.checkpoint_every > 0 && (i + 1 - first) % options.checkpoint_every == 0;
    if (!options.save_map.empty() && due) mapper.SaveMap(options.save_map, frames_fused(i + 1), sequence.times[i]);
  };
  const LoopTotals totals = FuseFrames(mapper, sequence, first, options.frames_in_flight, checkpoint);
  const double esdf_ms = options.mapper.esdf.enabled ? mapper.UpdateEsdf() : 0.0;
  if (!options.save_map.empty()) {
    // With no frame left to fuse the map keeps its own last stamp, so the next resume skips them too.
    const double last = first < sequence.times.size() ? sequence.times.back() : resume.last_time;
    mapper.SaveMap(options.save_map, frames_fused(sequence.times.size()), last);
  }
  const MapOutputs map = ExtractOutputs(mapper, options.mapper.mesh);
  AddLoopMetrics(mapper, map, totals, sequence.times.size() - first, esdf_ms, options, evict, metrics);
  if (!sequence.ground_truth_mesh.empty())
    ScoreAgainstTruth(mapper, map, sequence.ground_truth_mesh, options.evaluation, metrics);
  WriteOutputs(mapper, map, sequence, options, out_dir, esdf_ms, metrics);
  if (surface_voxels) *surface_voxels = map.voxels;
  return metrics;
}

}  // namespace confmap
