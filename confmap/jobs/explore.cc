#include "confmap/jobs/explore.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <spdlog/spdlog.h>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/timer.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/io/ply.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/plan/inspection.h"
#include "confmap/stereo/stereo_rig.h"
#include "confmap/viz/map_render.h"
#include "confmap/viz/plots.h"

namespace confmap {

const std::vector<std::pair<ExplorePlanner, std::string>>& EnumNames<ExplorePlanner>::Get() {
  static const std::vector<std::pair<ExplorePlanner, std::string>> names = {
      {ExplorePlanner::kConfidence, "confidence"}, {ExplorePlanner::kFrontier, "frontier"}, {ExplorePlanner::kLap, "lap"}};
  return names;
}

void ExploreOptions::Validate() const {
  // A dive ends when its budget is flown: an infinite or astronomical one would never end.
  if (!(budget_m > 0 && budget_m <= kMaxExploreBudgetM))
    Fail("budget_m (--budget-m): must be more than 0 and at most {} m, got {}", kMaxExploreBudgetM, budget_m);
  if (!(frame_spacing_m > 0.01 && frame_spacing_m <= 10))
    Fail("frame_spacing_m (--frame-spacing): must be more than 0.01 m and at most 10 m, got {}", frame_spacing_m);
  if (!(max_turn_deg > 0 && max_turn_deg <= 180)) Fail("max_turn_deg: must be in (0, 180], got {}", max_turn_deg);
  if (warmup_frames < 0) Fail("warmup_frames: must be at least 0, got {}", warmup_frames);
  if (max_failed_decisions < 1) Fail("max_failed_decisions: must be at least 1, got {}", max_failed_decisions);
  planner.Validate("planner");
  sim::Validate(simulator);
}

namespace {

constexpr double kFrameSeconds = 0.1;  // the simulator's frame rate: 10 frames a second

float WrapAngle(float a) { return std::atan2(std::sin(a), std::cos(a)); }

StereoCalibration RectifiedCalibration(const sim::CameraRig& rig) {
  StereoCalibration c;
  const PinholeCamera& k = rig.camera;
  c.cam0.K = cv::Matx33d(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  c.cam0.distortion = {0, 0, 0, 0};
  c.cam0.size = cv::Size(k.width, k.height);
  c.cam1 = c.cam0;
  c.T = cv::Vec3d(-rig.baseline, 0, 0);
  c.source = "the simulator's rig";
  return c;
}

MapperOptions ExploreMapperOptions(const ExploreOptions& o) {
  MapperOptions m = o.run.mapper;
  m.esdf.enabled = true;  // the planner's collision checks
  return m;
}

// The dive in progress: the world, the map, and the poses flown so far.
class Dive {
 public:
  Dive(const ExploreOptions& o, const sim::SimulatorOptions& simulator)
      : options_(o),
        sim_(sim::MakeSimulation(simulator)),
        lap_(sim_.poses),
        mapper_(ExploreMapperOptions(o), StereoRig::Rectified(sim_.rig.camera, sim_.rig.baseline)),
        inspection_(o.planner) {
    sim_.poses.clear();
    const Transform& start = lap_.front().T_world_cam;
    position_ = start.translation().cast<float>();
    const Eigen::Vector3d forward = start.linear().col(2);
    yaw_ = static_cast<float>(std::atan2(forward.y(), forward.x()));
  }

  // Renders and maps the view from T_world_cam; `moved` metres since the last frame.
  void Fly(const Transform& T_world_cam, double moved) {
    const int64_t stamp = options_.simulator.trajectory.start_ns + std::llround(sim_.poses.size() * kFrameSeconds * 1e9);
    sim_.poses.push_back({stamp, T_world_cam});
    const sim::StereoFrame frame = sim_.Render(sim_.poses.size() - 1);
    mapper_.Integrate(frame.left, frame.right, T_world_cam);
    inspection_.RecordView(Map(), T_world_cam, mapper_.last_stereo().depth, mapper_.last_stereo().confidence);
    position_ = T_world_cam.translation().cast<float>();
    length_ += moved;
  }

  // Turns on the spot, at most max_turn_deg a frame, until facing `yaw`.
  void TurnTo(const ViewPlanner& views, float yaw) {
    const float step = static_cast<float>(options_.max_turn_deg * M_PI / 180.0);
    while (std::abs(WrapAngle(yaw - yaw_)) > 1e-3f) {
      yaw_ = WrapAngle(yaw_ + std::clamp(WrapAngle(yaw - yaw_), -step, step));
      Fly(views.CameraPose(position_, yaw_), 0.0);
    }
  }

  // Flies the path a frame every frame_spacing_m, turning towards `yaw` on the way, until its end
  // or the budget; then turns to `yaw`.
  void FlyPath(const ViewPlanner& views, const std::vector<Eigen::Vector3f>& path, float yaw) {
    const float spacing = static_cast<float>(options_.frame_spacing_m);
    const float step = static_cast<float>(options_.max_turn_deg * M_PI / 180.0);
    float carried = 0;  // metres into the current segment at which the next frame falls
    for (std::size_t i = 1; i < path.size() && !Spent(); ++i) {
      const Eigen::Vector3f a = path[i - 1], b = path[i];
      const float length = (b - a).norm();
      for (float t = spacing - carried; t <= length && !Spent(); t += spacing) {
        yaw_ = WrapAngle(yaw_ + std::clamp(WrapAngle(yaw - yaw_), -step, step));
        Fly(views.CameraPose(a + (b - a) * (t / length), yaw_), spacing);
        carried = length - t;
      }
      if (length < spacing - carried) carried += length;
    }
    if (!Spent()) TurnTo(views, yaw);
  }

  // The simulator's lap, cut where it reaches the budget; `every` is called each 25 frames.
  void FlyLap(const std::function<void()>& every) {
    for (std::size_t i = 0; i < lap_.size() && !Spent(); ++i) {
      const double moved = i ? (lap_[i].T_world_cam.translation() - lap_[i - 1].T_world_cam.translation()).norm() : 0.0;
      Fly(lap_[i].T_world_cam, moved);
      if (i % 25 == 0) every();
    }
  }

  bool Spent() const { return length_ >= options_.budget_m; }
  InspectedMap Map() const { return {mapper_.tsdf(), mapper_.esdf(), mapper_.camera(), mapper_.origin().vector()}; }

  const ExploreOptions& options_;
  sim::Simulation sim_;
  std::vector<sim::TrajectoryPose> lap_;
  Mapper mapper_;
  Inspection inspection_;  // what the views flown have looked through, and the confidence they got
  Eigen::Vector3f position_;
  float yaw_ = 0;
  double length_ = 0;
};

// The share of the truth's vertices that have an observed surface voxel within `tolerance`, and
// of those, the share whose nearest such voxel's fused confidence is below 0.5, and their mean.
struct Coverage {
  double observed_share = 0, low_confidence_share = 0, mean_confidence = 0;
};

Coverage SurfaceCoverage(const TsdfLayer& tsdf, const Mesh& truth, float tolerance, float min_weight) {
  const GridGeometry& g = tsdf.geometry();
  const int reach = static_cast<int>(std::ceil(tolerance / g.voxel_size()));
  std::size_t observed = 0, low = 0;
  double sum = 0;
  for (const Eigen::Vector3f& p : truth.vertices) {
    const GlobalVoxelIndex c = g.VoxelOf(p);
    float best = tolerance * tolerance, confidence = NAN;
    for (int dz = -reach; dz <= reach; ++dz)
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          const GlobalVoxelIndex v{c.x + dx, c.y + dy, c.z + dz};
          const TsdfVoxel* voxel = tsdf.FindVoxel(v);
          if (!voxel || voxel->weight < min_weight || voxel->free_space || std::abs(voxel->distance) > g.voxel_size()) continue;
          const float d = (g.VoxelCenter(v) - p).squaredNorm();
          if (d <= best) best = d, confidence = voxel->confidence;
        }
    if (std::isnan(confidence)) continue;
    ++observed;
    low += confidence < 0.5f;
    sum += confidence;
  }
  Coverage out;
  if (truth.vertices.empty() || !observed) return out;
  out.observed_share = double(observed) / truth.vertices.size();
  out.low_confidence_share = double(low) / observed;
  out.mean_confidence = sum / observed;
  return out;
}

// The confidence the frames flown got by range and incidence: what the planner learnt.
nlohmann::json ModelJson(const StereoConfidenceModel& model) {
  nlohmann::json mean = nlohmann::json::array(), pixels = nlohmann::json::array();
  for (int r = 0; r < StereoConfidenceModel::kRangeCells; ++r) {
    nlohmann::json m = nlohmann::json::array(), n = nlohmann::json::array();
    for (int i = 0; i < StereoConfidenceModel::kIncidenceCells; ++i) {
      const float c = model.cell_mean(r, i);
      m.push_back(std::isnan(c) ? nlohmann::json(nullptr) : nlohmann::json(std::round(c * 1e3) / 1e3));
      n.push_back(model.cell_pixels(r, i));
    }
    mean.push_back(m);
    pixels.push_back(n);
  }
  return {{"range_cell_m", StereoConfidenceModel::kRangeCell},
          {"cos_incidence_cells", StereoConfidenceModel::kIncidenceCells},
          {"mean_confidence", mean},
          {"pixels", pixels}};
}

nlohmann::json ScoreJson(const ViewScore& s) {
  const Eigen::Vector3d p = s.T_world_cam.translation();
  const Eigen::Vector3d f = s.T_world_cam.linear().col(2);
  return {{"position", {p.x(), p.y(), p.z()}}, {"yaw_deg", std::atan2(f.y(), f.x()) * 180.0 / M_PI},
          {"frontier", s.frontier}, {"confidence_gain", s.confidence_gain}, {"path_cost_m", s.path_cost},
          {"utility", s.utility}};
}

// One decision of the planner and the flight it leads to; false when no view was reachable.
bool Decide(Dive& dive, int index, const Mesh& truth, nlohmann::json& decisions, double& planning_ms) {
  dive.mapper_.UpdateEsdf();
  const Coverage so_far = SurfaceCoverage(dive.mapper_.tsdf(), truth, dive.options_.run.evaluation.tolerance,
                                          ExploreMapperOptions(dive.options_).mesh.min_weight);
  ViewPlannerOptions options = dive.options_.planner;
  if (dive.options_.planner_kind == ExplorePlanner::kFrontier) options.confidence_weight = 0.0f;
  // Stay in the water body by the robot's radius: below its surface, which no stereo camera sees,
  // and above its bottom (the tank's floor, known as its depth is), where a texture-poor patch
  // leaves the map unobserved and the blind spot around the robot would let it sink.
  const Eigen::AlignedBox3d& water = dive.sim_.world.water;
  options.path.max_z = std::min(options.path.max_z, static_cast<float>(water.max().z()) - options.path.robot_radius);
  options.path.min_z =
      std::max(options.path.min_z, static_cast<float>(water.min().z()) + options.path.robot_radius);
  StereoConfidenceModel model;
  Timer timer;
  const ViewDecision decision = dive.inspection_.Next(dive.Map(), dive.position_.cast<double>(), index, options, &model);
  const double ms = 1e3 * timer.Seconds();
  planning_ms += ms;
  nlohmann::json record = {{"index", index}, {"planning_ms", ms}, {"path_length_m", dive.length_},
                           {"model_best", model.best}, {"observed_surface_share", so_far.observed_share},
                           {"mean_surface_confidence", so_far.mean_confidence},
                           {"low_confidence_share", so_far.low_confidence_share},
                           {"candidates", nlohmann::json::array()}};
  for (std::size_t k = 0; k < std::min<std::size_t>(10, decision.candidates.size()); ++k)
    record["candidates"].push_back(ScoreJson(decision.candidates[k]));
  record["candidates_scored"] = decision.candidates.size();
  if (decision.found) {
    record["chosen"] = ScoreJson(decision.chosen);
    record["path_points"] = decision.path.points.size();
  }
  decisions.push_back(record);
  const ViewPlanner views(dive.mapper_.tsdf(), dive.mapper_.esdf(), dive.mapper_.camera(), options);  // camera poses
  if (!decision.found) {
    dive.TurnTo(views, WrapAngle(dive.yaw_ + static_cast<float>(M_PI / 3)));  // look elsewhere, then try again
    return false;
  }
  const Eigen::Vector3d f = decision.chosen.T_world_cam.linear().col(2);
  dive.FlyPath(views, decision.path.points, static_cast<float>(std::atan2(f.y(), f.x())));
  return true;
}

// explore.png: the observed share of the truth's surface and its mean confidence against the
// path flown, at each decision and at the end.
void WriteProgressPlot(const std::string& path, const nlohmann::json& decisions, double length, const Coverage& end) {
  std::vector<double> x;
  PlotSeries observed{"observed share of the surface", {}, cv::Scalar(200, 80, 0)};
  PlotSeries confidence{"mean confidence of the observed surface", {}, cv::Scalar(0, 120, 255)};
  for (const nlohmann::json& d : decisions) {
    x.push_back(d["path_length_m"].get<double>());
    observed.y.push_back(d["observed_surface_share"].get<double>());
    confidence.y.push_back(d["mean_surface_confidence"].get<double>());
  }
  x.push_back(length);
  observed.y.push_back(end.observed_share);
  confidence.y.push_back(end.mean_confidence);
  WritePng(path, PlotLines(x, {observed, confidence}, "path flown (m)", "share, confidence", 1.0));
}

// The simulator's options with the lap sampled every frame_spacing_m (unless frames are given), so
// the lap control flies at the planners' frame spacing.
sim::SimulatorOptions LapAtFrameSpacing(const ExploreOptions& o) {
  sim::SimulatorOptions s = o.simulator;
  if (s.trajectory.frames != 0) return s;
  const std::vector<sim::TrajectoryPose> poses = sim::MakeSimulation(s).poses;
  double length = 0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    length += (poses[i].T_world_cam.translation() - poses[i - 1].T_world_cam.translation()).norm();
  s.trajectory.frames = std::max(2, static_cast<int>(std::ceil(length / o.frame_spacing_m)));
  return s;
}

// The frames flown as a sequence for MapSequence: the run's folder as `confmap run` writes it.
StereoSequence FlownSequence(const sim::Simulation& sim, const std::string& truth_path) {
  StereoSequence sequence;
  sequence.calibration = RectifiedCalibration(sim.rig);
  sequence.size = cv::Size(sim.rig.camera.width, sim.rig.camera.height);
  for (const sim::TrajectoryPose& p : sim.poses) {
    sequence.T_world_cam0.push_back(p.T_world_cam);
    sequence.times.push_back(p.stamp_ns * 1e-9);
  }
  sequence.read = [&sim](std::size_t i, cv::Mat& left, cv::Mat& right) {
    sim::StereoFrame f = sim.Render(i);
    left = f.left;
    right = f.right;
  };
  sequence.ground_truth_mesh = truth_path;
  return sequence;
}

// The warm-up turn on the spot, then decisions until the budget is flown or none is reachable.
void FlyPlanned(Dive& dive, const Mesh& truth, nlohmann::json& decisions, double& planning_ms, int& decided) {
  const ExploreOptions& options = dive.options_;
  const ViewPlanner turn(dive.mapper_.tsdf(), dive.mapper_.esdf(), dive.mapper_.camera(), options.planner);
  const float step = 2.0f * static_cast<float>(M_PI) / std::max(options.warmup_frames, 1);
  for (int i = 0; i < options.warmup_frames; ++i) dive.Fly(turn.CameraPose(dive.position_, dive.yaw_ = WrapAngle(dive.yaw_ + step)), 0.0);
  int failed_in_a_row = 0;
  while (!dive.Spent() && failed_in_a_row < options.max_failed_decisions) {
    const bool ok = Decide(dive, decided++, truth, decisions, planning_ms);
    failed_in_a_row = ok ? 0 : failed_in_a_row + 1;
    spdlog::info("explore: decision {}: {:.1f} of {:.0f} m flown, {} frames", decided, dive.length_, options.budget_m,
                 dive.sim_.poses.size());
  }
}

}  // namespace

nlohmann::json Explore(const ExploreOptions& options, const std::string& out_dir) {
  options.Validate();
  options.run.Validate();
  // Claimed before the first file, and cleared of an earlier dive's results, so the folder never
  // holds one dive's figures beside another's ground truth.
  const OutputFolder folder(out_dir);
  RemoveStaleOutputs(out_dir, {"plan.json", "explore.png"});
  Dive dive(options, LapAtFrameSpacing(options));
  const Mesh truth = sim::WorldMesh(dive.sim_.world, options.simulator.mesh_resolution);
  WritePly(out_dir + "/ground_truth_mesh.ply", truth);
  nlohmann::json decisions = nlohmann::json::array();
  double planning_ms = 0;
  int decided = 0;
  Timer timer;
  if (options.planner_kind == ExplorePlanner::kLap) {
    dive.FlyLap([&] {
      const Coverage c = SurfaceCoverage(dive.mapper_.tsdf(), truth, options.run.evaluation.tolerance,
                                         ExploreMapperOptions(options).mesh.min_weight);
      decisions.push_back({{"path_length_m", dive.length_}, {"observed_surface_share", c.observed_share},
                           {"mean_surface_confidence", c.mean_confidence}});
    });
  } else {
    FlyPlanned(dive, truth, decisions, planning_ms, decided);
  }
  const double loop_s = timer.Seconds();
  const Coverage coverage = SurfaceCoverage(dive.mapper_.tsdf(), truth, options.run.evaluation.tolerance,
                                            ExploreMapperOptions(options).mesh.min_weight);
  const StereoSequence sequence = FlownSequence(dive.sim_, out_dir + "/ground_truth_mesh.ply");
  RunOptions run = options.run;
  run.mapper = ExploreMapperOptions(options);
  SequenceJobHooks hooks;
  hooks.folder_claimed = true;
  ExploreOptions echoed = options;  // the explore options, not only the run's
  hooks.config_yaml = OptionsToYaml(echoed);
  hooks.before_metrics = [&](nlohmann::json& metrics) {
    const MeshDistance to_truth(truth, 1.0, 0.1);
    double min_clearance = 1.0;
    for (const Transform& T : sequence.T_world_cam0)
      min_clearance = std::min(min_clearance, to_truth.Distance(T.translation().cast<float>()));
    metrics["explore"] = {{"planner", EnumToString(options.planner_kind)}, {"seed", options.simulator.seed}};
    metrics["path_length_m"] = dive.length_;
    metrics["budget_m"] = options.budget_m;
    metrics["decisions"] = decided;
    metrics["planning_ms_per_view"] = decided ? planning_ms / decided : 0.0;
    metrics["explore_loop_s"] = loop_s;
    metrics["min_clearance_m"] = min_clearance;
    metrics["observed_surface_share"] = coverage.observed_share;
    metrics["low_confidence_share"] = coverage.low_confidence_share;
    metrics["mean_surface_confidence"] = coverage.mean_confidence;
    WriteProgressPlot(out_dir + "/explore.png", decisions, dive.length_, coverage);
    // The lap's "decisions" are its progress every 25 frames: it decides nothing.
    nlohmann::json plan = {{options.planner_kind == ExplorePlanner::kLap ? "progress" : "decisions", decisions},
                           {"confidence_model", ModelJson(dive.inspection_.model())}};
    WriteTextFileAtomically(out_dir + "/plan.json", JsonFileText(plan));
  };
  return MapSequence(sequence, run, out_dir, nlohmann::json::object(), nullptr, hooks);
}

}  // namespace confmap