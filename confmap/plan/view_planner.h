// Where to look next. Candidate camera poses in free space around the robot (positions, each at a
// few headings), each scored by what a view from there would add to the map: rays that reach space
// no view has looked through yet (frontiers), and the confidence the view would add, both to
// surface seen with a low confidence that it would see closer or more head-on and to the surface
// it would newly map beyond a frontier, less the way there. The best reachable candidate is the
// next view, with its path.
// Owns: sampling candidates and the ray casting that scores them.
// Does not own: what confidence a view gives (confidence_model.h), paths (path_planner.h), the map
// (tsdf/, esdf/), flying or rendering.
#pragma once

#include <string>
#include <vector>

#include "confmap/core/camera.h"
#include "confmap/esdf/esdf_layer.h"
#include "confmap/plan/confidence_model.h"
#include "confmap/plan/path_planner.h"
#include "confmap/plan/viewed_space.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

struct ViewPlannerOptions {
  int candidates = 32;             // positions sampled per decision
  int headings = 6;                // headings scored at each position (turning on the spot costs no path)
  float sample_radius = 2.5f;      // metres around the robot
  float max_height_change = 0.5f;  // metres up or down from the robot's depth
  float pitch_deg = -15.0f;        // the camera looks this far below the horizon
  float max_range = 5.0f;          // metres: a ray that meets nothing by then adds nothing
  int rays_x = 12, rays_y = 9;     // the frustum's ray grid
  float frontier_weight = 1.0f;    // utility of the share of rays that reach unobserved space
  float confidence_weight = 8.0f;  // … of the mean confidence gain over the rays; 0: the frontier planner
  float path_weight = 0.1f;        // cost per metre of the way there
  float min_weight = 1e-4f;        // TSDF voxels below this weight are unobserved
  uint64_t seed = 1;
  PathPlannerOptions path;
  ViewedSpaceOptions viewed;  // what the flown views have looked through, for whoever keeps a ViewedSpace

  void Validate(const std::string& context) const;
};

template <class V>
void VisitFields(V& v, ViewPlannerOptions& o) {
  v("candidates", o.candidates);
  v("headings", o.headings);
  v("sample_radius", o.sample_radius);
  v("max_height_change", o.max_height_change);
  v("pitch_deg", o.pitch_deg);
  v("max_range", o.max_range);
  v("rays_x", o.rays_x);
  v("rays_y", o.rays_y);
  v("frontier_weight", o.frontier_weight);
  v("confidence_weight", o.confidence_weight);
  v("path_weight", o.path_weight);
  v("min_weight", o.min_weight);
  v("seed", o.seed);
  v("path", o.path);
  v("viewed", o.viewed);
}

struct ViewScore {
  Transform T_world_cam = Transform::Identity();
  float frontier = 0;  // share of the rays that reach unobserved space no view has looked through
  // Mean over the rays of the confidence the view adds: max(0, predicted − present) where a ray
  // meets surface, and the predicted confidence head-on at the frontier where it reaches new space.
  float confidence_gain = 0;
  float path_cost = 0;        // metres: along the lattice while scoring; the planned path's once chosen
  float utility = 0;
};

struct ViewDecision {
  bool found = false;  // a candidate was reachable: chosen and path are set
  ViewScore chosen;
  PlannedPath path;
  std::vector<ViewScore> candidates;  // every candidate scored, best first
};

class ViewPlanner {
 public:
  // Keeps references to the layers (and `viewed`, if given): they must outlive the planner and
  // not change while it plans. Without `viewed` every unobserved voxel counts as unseen.
  ViewPlanner(const TsdfLayer& tsdf, const EsdfLayer& esdf, const PinholeCamera& camera,
              const ViewPlannerOptions& options, const StereoConfidenceModel& model = {},
              const ViewedSpace* viewed = nullptr);

  // The camera pose at `position` looking along `yaw` (radians from world x, about world z) and
  // the options' pitch; image "down" towards world −z.
  Transform CameraPose(const Eigen::Vector3f& position, float yaw) const;

  // What a view from T_world_cam adds, reached from `from`.
  ViewScore Score(const Transform& T_world_cam, const Eigen::Vector3f& from) const;

  // Samples candidate positions around `from` (reproducibly: the options' seed and
  // `decision_index`), scores each at `headings` headings and keeps its best, and returns the best
  // candidate that a path from `from` reaches, with every candidate's score; not found when none
  // of the best eight is reachable.
  ViewDecision Next(const Eigen::Vector3f& from, int decision_index = 0) const;

 private:
  float RayGain(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, bool& frontier) const;

  const TsdfLayer& tsdf_;
  const EsdfLayer& esdf_;
  PinholeCamera camera_;
  ViewPlannerOptions options_;
  StereoConfidenceModel model_;
  const ViewedSpace* viewed_;
  PathPlanner paths_;
};

}  // namespace confmap
