#include "confmap/jobs/dataset_run.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <memory>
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

// What the loop needs of a sequence whatever its frames are: their poses (cam0 of a stereo rig,
// or the depth camera), stamps and truth.
struct SequenceView {
  const std::vector<Transform>& T_world_cam;
  const std::vector<double>& times;
  const std::string& ground_truth_mesh;
  bool stereo;
  std::function<nlohmann::json()> input_counts;  // a depth source's `depth_input` counts; empty for stereo
};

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

// One kind of source's frames as the loop takes them: each call fuses the next frame, in order.
class FrameFeed {
 public:
  virtual ~FrameFeed() = default;
  virtual MapperFrameStats FuseNext(const Transform& T_world_cam) = 0;
};

// The sequence's prepared pairs from `first` on, in order. Frames are read one ahead on a reader
// thread (so the reads stay in order and one at a time); with k frames in flight the stereo of
// the next k − 1 frames runs on worker threads, each with its own matcher slot, while the caller
// fuses the current one. Frame i uses slot i mod k: it is taken before frame i + k is launched,
// so no slot serves two frames at once.
class StereoFeed : public FrameFeed {
 public:
  StereoFeed(Mapper& mapper, const StereoSequence& sequence, std::size_t first, std::size_t in_flight)
      : mapper_(mapper), sequence_(sequence), n_(sequence.T_world_cam0.size()), in_flight_(in_flight), next_(first) {
    mapper_.SetStereoSlots(in_flight_);
    if (next_ < n_) StartRead(next_);
  }

  // Fuses the next pair; rethrows what reading or matching it threw.
  MapperFrameStats FuseNext(const Transform& T_world_cam0) override {
    while (next_ < n_ && queue_.size() < in_flight_) Launch();
    Mapper::PreparedPair pair = queue_.front().get();
    queue_.pop_front();
    return mapper_.Fuse(std::move(pair), T_world_cam0);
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

// Depth frames from `first` on, each read on a reader thread while the one before it is fused.
class DepthFeed : public FrameFeed {
 public:
  DepthFeed(Mapper& mapper, const DepthSequence& sequence, std::size_t first)
      : mapper_(mapper), sequence_(sequence), n_(sequence.T_world_cam.size()), next_(first) {
    if (next_ < n_) StartRead();
  }

  MapperFrameStats FuseNext(const Transform& T_world_cam) override {
    DepthFrame frame = read_ahead_.get();  // rethrows what reading it threw; nothing after it is read
    if (++next_ < n_) StartRead();
    return mapper_.IntegrateDepth(std::move(frame), T_world_cam);
  }

 private:
  void StartRead() {
    read_ahead_ = std::async(std::launch::async, [this, i = next_] { return sequence_.read(i); });
  }

  Mapper& mapper_;
  const DepthSequence& sequence_;
  const std::size_t n_;
  std::size_t next_;
  std::future<DepthFrame> read_ahead_;
};

// Fuses frames first..n−1 in order (so the map is the one a serial loop makes); after_frame(i)
// runs after each (checkpoints).
LoopTotals FuseFrames(Mapper& mapper, const SequenceView& sequence, FrameFeed& feed, std::size_t first,
                      const std::function<void(std::size_t)>& after_frame) {
  LoopTotals totals;
  const std::size_t n = sequence.T_world_cam.size();
  ProgressLine progress(sequence.stereo ? "run" : "fuse-depth", n - first);
  Timer wall;
  for (std::size_t i = first; i < n; ++i) {
    const MapperFrameStats s = feed.FuseNext(sequence.T_world_cam[i]);
    totals.Add(s);
    std::string memory;
    if (mapper.spilled_blocks() > 0)
      memory = fmt::format(", map {:.0f} MiB in memory, {} blocks spilled", mapper.resident_mb(), mapper.spilled_blocks());
    const std::string stages =
        sequence.stereo ? fmt::format("stereo {:.0f} ms, confidence {:.0f} ms, ", s.stereo_ms, s.confidence_ms) : "";
    progress.Update(i + 1 - first, fmt::format("{}integration {:.0f} ms{}", stages, s.integration_ms, memory));
    if (after_frame) after_frame(i);
  }
  progress.Finish();
  totals.loop_s = wall.Seconds();
  return totals;
}

// What the map is scored and written as: the thresholded mesh and voxels, and every observed voxel.
struct MapOutputs {
  Mesh mesh;                // the mesh options' colour and thresholds
  double mesh_ms = 0;
  PointCloud voxels;        // confidence-coloured, the same thresholds
  MeshOptions all;          // every observed voxel (the plain struct's min_weight, no confidence cut)
  PointCloud all_voxels;
};

MapOutputs ExtractOutputs(Mapper& mapper, const MeshOptions& mesh_options) {
  mapper.RestoreAll();  // the whole map, spilled blocks included
  MapOutputs out;
  Timer mesh_timer;
  out.mesh = mapper.ExtractMesh(mesh_options);
  out.mesh_ms = 1e3 * mesh_timer.Seconds();
  MeshOptions coloured = mesh_options;
  coloured.color = MeshColor::kConfidence;
  out.voxels = mapper.SurfaceVoxels(coloured);
  // The mesh thresholds trade completeness for accuracy and keep only voxels the confidence already
  // trusts, so the map is also scored without them.
  out.all = mesh_options;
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
  metrics["ground_truth_mesh"] = truth_path;
  // A mesh without a vertex has no accuracy: null with the reason, not the perfect 0 that an
  // average over no vertices would give. Its completeness, 0, is honest.
  auto accuracy = [&](const Mesh& mesh, const std::string& suffix, const char* reason) {
    const MeshAccuracy acc = EvaluateMesh(mesh, truth, evaluation.tolerance, evaluation.sample_spacing);
    for (const auto& [key, value] : {std::pair{"accuracy_mean_m", acc.mean}, std::pair{"accuracy_rmse_m", acc.rmse},
                                     std::pair{"accuracy_p90_m", acc.p90}}) {
      if (mesh.vertices.empty()) metrics[key + suffix] = nullptr;
      else metrics[key + suffix] = value;
    }
    if (mesh.vertices.empty()) metrics["accuracy_missing" + suffix] = reason;
    metrics["completeness" + suffix] = acc.completeness;
    return acc;
  };
  const MeshAccuracy acc = accuracy(map.mesh, "", "the mesh is empty: no voxel passes the mesh thresholds");
  metrics["completeness_tolerance_m"] = acc.tolerance;
  accuracy(mapper.ExtractMesh(map.all), "_unthresholded", "the map has no observed surface");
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
bool CheckMemory(const Mapper& mapper, const SequenceView& sequence, const RunOptions& options, nlohmann::json& metrics) {
  const TsdfOptions& tsdf = mapper.options().tsdf;
  const bool evict = options.mapper.max_memory_mb > 0 && !options.mapper.esdf.enabled;
  const std::vector<Transform> one_view(sequence.T_world_cam.begin(), sequence.T_world_cam.begin() + 1);
  const MapMemoryEstimate memory = EstimateMapMemory(tsdf, tsdf.allocate_free_space, options.mapper.esdf.enabled,
                                                     mapper.camera(), evict ? one_view : sequence.T_world_cam);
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
ResumePoint Resume(Mapper& mapper, const SequenceView& sequence, const RunOptions& options, nlohmann::json& metrics) {
  ResumePoint point;
  if (options.resume.empty()) return point;
  const MapFileInfo saved = mapper.LoadMap(options.resume);
  // The rule decides what a voxel's weight and confidence mean; frames fused under another would
  // give a map that follows neither (merge refuses the same).
  if (saved.tsdf.weight_update != options.mapper.tsdf.weight_update)
    Fail("{}: the map was fused with weight update '{}', not mapper.tsdf.weight_update (--weight-update) '{}'; resume "
         "it with its own rule", options.resume, EnumToString(saved.tsdf.weight_update),
         EnumToString(options.mapper.tsdf.weight_update));
  while (point.first < sequence.times.size() && sequence.times[point.first] <= saved.last_time + 1e-9) ++point.first;
  point.frames_before = saved.frames;
  point.last_time = saved.last_time;
  metrics["resumed"] = {{"map", options.resume}, {"frames_in_map", saved.frames}, {"frames_skipped", point.first}};
  spdlog::info("run: resuming {} ({} frames fused); {} of {} frames left", options.resume, saved.frames,
               sequence.times.size() - point.first, sequence.times.size());
  return point;
}

// The loop's speed, stage times, filtering, map size and memory figures; the stereo stages' times
// and the stereo filtering only where the frames are stereo pairs.
void AddLoopMetrics(const Mapper& mapper, const MapOutputs& map, const LoopTotals& t, std::size_t frames, double esdf_ms,
                    const RunOptions& options, bool stereo, bool evict, nlohmann::json& metrics) {
  const std::size_t n = std::max<std::size_t>(1, frames);
  nlohmann::json stage_ms = {{"integration", t.integration_ms / n}, {"mesh", map.mesh_ms}, {"esdf", esdf_ms}};
  if (stereo) {
    stage_ms.update({{"rectify", t.rectify_ms / n}, {"stereo", t.stereo_ms / n}, {"confidence", t.confidence_ms / n},
                     {"depth", t.depth_ms / n}});
    metrics["filtering"] = {{"pixels", t.pixels}, {"matched", t.matched}, {"kept_after_confidence_and_range", t.kept},
                            {"matched_share", t.pixels ? double(t.matched) / t.pixels : 0.0},
                            {"kept_share", t.pixels ? double(t.kept) / t.pixels : 0.0}};
  }
  metrics.update({
      {"frames", frames},
      {"fps", frames / std::max(t.loop_s, 1e-9)},
      {"stage_ms", stage_ms},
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
ViewData RunView(Mapper& mapper, const MapOutputs& map, const SequenceView& sequence, const RunOptions& options,
                 const std::string& out_dir, const nlohmann::json& metrics) {
  ViewData view;
  view.title = std::filesystem::path(out_dir).lexically_normal().filename().string();
  // Every observed surface, not only what the mesh thresholds keep: the page's slider thresholds.
  view.mesh = mapper.ExtractMesh(map.all);
  view.voxels = map.all_voxels;
  for (const Transform& T_world_cam : sequence.T_world_cam)
    view.trajectory.push_back((T_world_cam.translation() - mapper.origin().vector()).cast<float>());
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
void WriteTrajectory(const std::string& path, const SequenceView& sequence) {
  std::vector<StampedPose> poses;
  for (std::size_t i = 0; i < sequence.T_world_cam.size(); ++i) poses.push_back({sequence.times[i], sequence.T_world_cam[i]});
  WriteTumTrajectory(path, poses);
}

// The run's files; config.yaml and then metrics.json last, so a folder with metrics.json is complete.
void WriteOutputs(Mapper& mapper, const MapOutputs& map, const SequenceView& sequence, const RunOptions& options,
                  const std::string& out_dir, double esdf_ms, const SequenceJobHooks& hooks, nlohmann::json& metrics) {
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
  if (hooks.before_metrics) hooks.before_metrics(metrics);
  RunOptions effective = options;
  effective.mapper.tsdf.allocate_free_space = mapper.options().tsdf.allocate_free_space;
  WriteTextFileAtomically(out_dir + "/config.yaml", !hooks.config_yaml.empty()
                                                        ? hooks.config_yaml
                                                        : PresetYamlLine(options.preset) + OptionsToYaml(effective));
  WriteTextFileAtomically(out_dir + "/metrics.json", JsonFileText(metrics));
}

// Removes the spill files of runs killed before they could (SIGKILL, a power cut): the folder is
// claimed, so no other job is spilling into it.
void RemoveStaleSpills(const std::string& out_dir) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(out_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("map.spill.tmp-", 0) != 0) continue;
    std::filesystem::remove(entry.path(), ec);
    if (ec) Fail("{}: cannot remove the spill file a killed run left: {}", entry.path().string(), ec.message());
    spdlog::info("removed {}, left by a run that was killed", entry.path().string());
  }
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

void RunOptions::ValidateInput() const {
  const int inputs = !dataset.empty() + !bag.path.empty() + !tum.path.empty();
  if (inputs == 0) Fail("run: give an input: --dataset (an EuRoC/ASL folder), --bag (a ROS 1 bag) or --tum (fuse-depth)");
  if (inputs > 1) {
    std::vector<std::string> given;
    if (!dataset.empty()) given.push_back("--dataset");
    if (!bag.path.empty()) given.push_back("--bag");
    if (!tum.path.empty()) given.push_back("--tum");
    Fail("run: give one input, not {}", fmt::format("{}", fmt::join(given, " and ")));
  }
  const std::string input = !dataset.empty() ? "--dataset" : !bag.path.empty() ? "--bag" : "--tum";
  // An option of another input is a mistake to say, not to ignore: it would map nothing, or
  // something else than the user meant.
  const BagOptions b;
  const TumOptions t;
  struct Foreign {
    bool set;
    const char* key;
    const char* belongs_to;
  };
  const bool is_bag = !bag.path.empty(), is_tum = !tum.path.empty();
  const Foreign foreign[] = {
      {!is_bag && bag.left_topic != b.left_topic, "bag.left_topic (--left-topic)", "--bag"},
      {!is_bag && bag.right_topic != b.right_topic, "bag.right_topic (--right-topic)", "--bag"},
      {!is_bag && bag.pose_topic != b.pose_topic, "bag.pose_topic (--pose-topic)", "--bag"},
      {!is_bag && (bag.tf_parent != b.tf_parent || bag.tf_child != b.tf_child), "bag.tf_parent/tf_child (--tf-frames)", "--bag"},
      {!is_bag && bag.max_pair_dt != b.max_pair_dt, "bag.max_pair_dt (--max-pair-dt)", "--bag"},
      {!is_bag && bag.depth_topic != b.depth_topic, "bag.depth_topic (--depth-topic)", "--bag"},
      {!is_bag && bag.confidence_topic != b.confidence_topic, "bag.confidence_topic (--confidence-topic)", "--bag"},
      {!is_bag && bag.confidence_convention != b.confidence_convention,
       "bag.confidence_convention (--confidence-convention)", "--bag"},
      {!is_bag && bag.ground_truth_mesh != b.ground_truth_mesh, "bag.ground_truth_mesh (--ground-truth)", "--bag"},
      {!is_tum && !(std::isnan(tum.fx) && std::isnan(tum.fy) && std::isnan(tum.cx) && std::isnan(tum.cy)),
       "tum.fx/fy/cx/cy", "--tum"},
      {!is_tum && (tum.depth_scale != t.depth_scale || tum.max_time_difference != t.max_time_difference),
       "tum.depth_scale/max_time_difference", "--tum"},
      {is_tum && !calib.empty(), "calib (--calib)", "--dataset or --bag"},
      {is_tum && !poses.empty(), "poses (--poses)", "--dataset"},
      {is_bag && !poses.empty(), "poses (--poses)", "--dataset"},
  };
  for (const Foreign& f : foreign)
    if (f.set) Fail("{}: applies to {} input, not to {}", f.key, f.belongs_to, input);
}

void RunOptions::CheckOutputApart(const std::string& out_dir) const {
  namespace fs = std::filesystem;
  auto real = [](const std::string& path) {
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
    return ec ? fs::absolute(path).lexically_normal() : p;
  };
  // Whether `path` is `folder` or lies inside it.
  auto within = [](const fs::path& path, const fs::path& folder) {
    const auto [f, p] = std::mismatch(folder.begin(), folder.end(), path.begin(), path.end());
    return f == folder.end() || (std::next(f) == folder.end() && f->empty());
  };
  const fs::path out = real(out_dir);
  const bool is_bag = !bag.path.empty();
  const std::string input = !dataset.empty() ? dataset : is_bag ? bag.path : tum.path;
  if (input.empty()) return;
  const fs::path data = is_bag ? real(bag.path).parent_path() : real(input);
  const char* kind = !dataset.empty() ? "data set" : is_bag ? "bag's folder" : "TUM folder";
  if (out == data) Fail("--out {}: is the input {} {}; give an output folder apart from the data", out_dir, kind, data.string());
  if (within(data, out))
    Fail("--out {}: holds the input {} {}; give an output folder apart from the data", out_dir, kind, data.string());
  if (!is_bag && within(out, data))
    Fail("--out {}: lies inside the input {} {}; give an output folder apart from the data", out_dir, kind, data.string());
}

nlohmann::json RunDataset(const RunOptions& options, const std::string& out_dir, PointCloud* surface_voxels) {
  if (options.dataset.empty()) Fail("--dataset: an EuRoC/ASL folder is required");
  options.ValidateInput();
  options.CheckOutputApart(out_dir);
  options.Validate();
  const StereoSequence sequence =
      ReadEurocSequence(options.dataset, options.calib, options.poses, options.frame_step, options.max_frames);
  return MapSequence(sequence, options, out_dir, nlohmann::json::object(), surface_voxels);
}

nlohmann::json RunTum(const RunOptions& options, const std::string& out_dir) {
  if (options.tum.path.empty()) Fail("--tum: a TUM RGB-D folder is required");
  options.ValidateInput();
  options.CheckOutputApart(out_dir);
  options.Validate();
  const DepthSequence sequence = ReadTumDepthSequence(options.tum, options.frame_step, options.max_frames);
  return MapSequence(sequence, options, out_dir);
}

namespace {

// The job over any source: `mapper` is built for the sequence's frames, `make_feed(first)` gives
// the frames from `first` on.
nlohmann::json MapFrames(Mapper& mapper, const SequenceView& sequence,
                         const std::function<std::unique_ptr<FrameFeed>(std::size_t)>& make_feed,
                         const RunOptions& options, const std::string& out_dir, nlohmann::json& metrics,
                         PointCloud* surface_voxels, const SequenceJobHooks& hooks) {
  const bool evict = CheckMemory(mapper, sequence, options, metrics);
  std::optional<OutputFolder> folder;  // before the first frame, not after the last
  if (!hooks.folder_claimed) folder.emplace(out_dir);
  RemoveStaleSpills(out_dir);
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
  const std::unique_ptr<FrameFeed> feed = make_feed(first);
  const LoopTotals totals = FuseFrames(mapper, sequence, *feed, first, checkpoint);
  // The field brought up to date once, after the last frame: the blocks every frame changed.
  const double esdf_ms = options.mapper.esdf.enabled ? mapper.UpdateEsdf() : 0.0;
  if (!options.save_map.empty()) {
    // With no frame left to fuse the map keeps its own last stamp, so the next resume skips them too.
    const double last = first < sequence.times.size() ? sequence.times.back() : resume.last_time;
    mapper.SaveMap(options.save_map, frames_fused(sequence.times.size()), last);
  }
  const MapOutputs map = ExtractOutputs(mapper, options.mapper.mesh);
  AddLoopMetrics(mapper, map, totals, sequence.times.size() - first, esdf_ms, options, sequence.stereo, evict, metrics);
  if (!sequence.stereo) {
    metrics["depth_input"] = sequence.input_counts ? sequence.input_counts() : nlohmann::json::object();
    metrics["depth_input"]["pixels"] = totals.pixels;
  }
  if (!sequence.ground_truth_mesh.empty())
    ScoreAgainstTruth(mapper, map, sequence.ground_truth_mesh, options.evaluation, metrics);
  WriteOutputs(mapper, map, sequence, options, out_dir, esdf_ms, hooks, metrics);
  if (surface_voxels) *surface_voxels = map.voxels;
  return metrics;
}

}  // namespace

nlohmann::json MapSequence(const StereoSequence& sequence, const RunOptions& options, const std::string& out_dir,
                           nlohmann::json metrics, PointCloud* surface_voxels, const SequenceJobHooks& hooks) {
  options.Validate();
  if (sequence.T_world_cam0.empty()) Fail("run: no frames to map");
  Mapper mapper(options.mapper, sequence.calibration, sequence.size);
  const SequenceView view{sequence.T_world_cam0, sequence.times, sequence.ground_truth_mesh, true, {}};
  const std::size_t in_flight = static_cast<std::size_t>(std::max(options.frames_in_flight, 1));
  return MapFrames(
      mapper, view,
      [&](std::size_t first) { return std::make_unique<StereoFeed>(mapper, sequence, first, in_flight); }, options,
      out_dir, metrics, surface_voxels, hooks);
}

nlohmann::json MapSequence(const DepthSequence& sequence, const RunOptions& options, const std::string& out_dir,
                           nlohmann::json metrics, PointCloud* surface_voxels, const SequenceJobHooks& hooks) {
  options.Validate();
  if (sequence.T_world_cam.empty()) Fail("run: no frames to map");
  Mapper mapper(options.mapper, sequence.camera);
  const SequenceView view{sequence.T_world_cam, sequence.times, sequence.ground_truth_mesh, false, sequence.input_counts};
  return MapFrames(
      mapper, view, [&](std::size_t first) { return std::make_unique<DepthFeed>(mapper, sequence, first); }, options,
      out_dir, metrics, surface_voxels, hooks);
}

}  // namespace confmap
