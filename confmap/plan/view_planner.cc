#include "confmap/plan/view_planner.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "confmap/core/error.h"

namespace confmap {

void ViewPlannerOptions::Validate(const std::string& context) const {
  if (candidates < 1) Fail("{}.candidates: must be at least 1, got {}", context, candidates);
  if (headings < 1) Fail("{}.headings: must be at least 1, got {}", context, headings);
  if (!(sample_radius > 0)) Fail("{}.sample_radius: must be positive metres, got {}", context, sample_radius);
  if (!(max_height_change >= 0)) Fail("{}.max_height_change: must be at least 0 m, got {}", context, max_height_change);
  if (!(max_range > 0)) Fail("{}.max_range: must be positive metres, got {}", context, max_range);
  if (rays_x < 1 || rays_y < 1) Fail("{}.rays_x, rays_y: must be at least 1, got {} and {}", context, rays_x, rays_y);
  if (!(frontier_weight >= 0 && confidence_weight >= 0 && path_weight >= 0))
    Fail("{}: frontier_weight, confidence_weight and path_weight must be at least 0", context);
  path.Validate(context + ".path");
  viewed.Validate(context + ".viewed");
}

ViewPlanner::ViewPlanner(const TsdfLayer& tsdf, const EsdfLayer& esdf, const PinholeCamera& camera,
                         const ViewPlannerOptions& options, const StereoConfidenceModel& model,
                         const ViewedSpace* viewed)
    : tsdf_(tsdf),
      esdf_(esdf),
      camera_(camera),
      options_(options),
      model_(model),
      viewed_(viewed),
      paths_(esdf, options.path) {
  options_.Validate("planner");
}

Transform ViewPlanner::CameraPose(const Eigen::Vector3f& position, float yaw) const {
  const double pitch = options_.pitch_deg * M_PI / 180.0;
  const Eigen::Vector3d forward(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  Transform T = Transform::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = forward.cross(right);  // image down
  T.linear().col(2) = forward;
  T.translation() = position.cast<double>();
  return T;
}

float ViewPlanner::RayGain(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, bool& frontier) const {
  const GridGeometry& g = tsdf_.geometry();
  const float step = 0.5f * g.voxel_size();
  frontier = false;
  for (float t = step; t <= options_.max_range; t += step) {
    const Eigen::Vector3f p = origin + t * direction;
    const TsdfVoxel* v = tsdf_.FindVoxel(g.VoxelOf(p));
    if (!v || (v->weight < options_.min_weight && !v->free_space)) {
      if (viewed_ && viewed_->Viewed(p)) continue;  // looked through before: open water, nothing to map
      frontier = true;  // the ray leaves what the map has seen: a surface beyond is new, at best this confidence
      return model_.Predict(t, 1.0f);
    }
    if (v->weight < options_.min_weight || v->distance > 0.0f) continue;
    // The surface: its normal from the field's gradient, for the incidence.
    Eigen::Vector3f gradient = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3f e = Eigen::Vector3f::Zero();
      e[k] = g.voxel_size();
      const TsdfVoxel* a = tsdf_.FindVoxel(g.VoxelOf(p + e));
      const TsdfVoxel* b = tsdf_.FindVoxel(g.VoxelOf(p - e));
      if (a && b && a->weight >= options_.min_weight && b->weight >= options_.min_weight) gradient[k] = a->distance - b->distance;
    }
    const float cos_incidence = gradient.norm() > 0 ? std::abs(gradient.normalized().dot(direction)) : 1.0f;
    return std::max(0.0f, model_.Predict(t, cos_incidence) - v->confidence);
  }
  return 0.0f;
}

ViewScore ViewPlanner::Score(const Transform& T_world_cam, const Eigen::Vector3f& from) const {
  ViewScore s;
  s.T_world_cam = T_world_cam;
  const Eigen::Vector3f origin = T_world_cam.translation().cast<float>();
  int frontier_rays = 0;
  double gain = 0;
  for (int j = 0; j < options_.rays_y; ++j)
    for (int i = 0; i < options_.rays_x; ++i) {
      const double u = (i + 0.5) * camera_.width / options_.rays_x - 0.5;
      const double v = (j + 0.5) * camera_.height / options_.rays_y - 0.5;
      const Eigen::Vector3f direction = (T_world_cam.linear() * camera_.Ray(u, v)).normalized().cast<float>();
      bool frontier = false;
      gain += RayGain(origin, direction, frontier);
      frontier_rays += frontier;
    }
  const int rays = options_.rays_x * options_.rays_y;
  s.frontier = static_cast<float>(frontier_rays) / rays;
  s.confidence_gain = static_cast<float>(gain / rays);
  s.path_cost = (origin - from).norm();
  s.utility = options_.frontier_weight * s.frontier + options_.confidence_weight * s.confidence_gain -
              options_.path_weight * s.path_cost;
  return s;
}

ViewDecision ViewPlanner::Next(const Eigen::Vector3f& from, int decision_index) const {
  std::mt19937_64 rng(options_.seed * 1000003ULL + static_cast<uint64_t>(decision_index));
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  ViewDecision decision;
  // Where a path from here reaches, and how far along it: only those places are candidates.
  const PathPlanner::Reach reach = paths_.Distances(from, 1.5f * options_.sample_radius);
  const GridGeometry& g = esdf_.geometry();
  for (int tries = 0; tries < 20 * options_.candidates && static_cast<int>(decision.candidates.size()) < options_.candidates;
       ++tries) {
    const float r = options_.sample_radius * std::sqrt(unit(rng)), angle = 2.0f * static_cast<float>(M_PI) * unit(rng);
    const Eigen::Vector3f p = from + Eigen::Vector3f(r * std::cos(angle), r * std::sin(angle),
                                                     options_.max_height_change * (2.0f * unit(rng) - 1.0f));
    const float first_yaw = 2.0f * static_cast<float>(M_PI) * unit(rng);
    const float way = reach.At(g, p);
    if (std::isnan(way) || paths_.Clearance(p) < options_.path.robot_radius) continue;
    ViewScore best;
    for (int h = 0; h < options_.headings; ++h) {
      const float yaw = first_yaw + 2.0f * static_cast<float>(M_PI) * h / options_.headings;
      ViewScore score = Score(CameraPose(p, yaw), from);
      if (h == 0 || score.utility > best.utility) best = score;
    }
    best.utility -= options_.path_weight * (way - best.path_cost);
    best.path_cost = way;  // the way there along the lattice, not the straight line
    decision.candidates.push_back(best);
  }
  std::stable_sort(decision.candidates.begin(), decision.candidates.end(),
                   [](const ViewScore& a, const ViewScore& b) { return a.utility > b.utility; });
  // The best few are planned, best first: the first that a path reaches is the next view.
  for (std::size_t k = 0; k < std::min<std::size_t>(8, decision.candidates.size()); ++k) {
    PlannedPath path = paths_.Plan(from, decision.candidates[k].T_world_cam.translation().cast<float>());
    if (!path.found) continue;
    decision.chosen = decision.candidates[k];
    decision.chosen.utility += options_.path_weight * (decision.chosen.path_cost - path.length);
    decision.chosen.path_cost = path.length;
    decision.path = std::move(path);
    decision.found = true;
    return decision;
  }
  return decision;
}

}  // namespace confmap
