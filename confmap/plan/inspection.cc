#include "confmap/plan/inspection.h"

namespace confmap {

Inspection::Inspection(const ViewPlannerOptions& options) : options_(options), viewed_(options.viewed) {}

void Inspection::RecordView(const InspectedMap& map, const Transform& T_world_cam, const cv::Mat& depth,
                            const cv::Mat& confidence) {
  Transform T_map_cam = T_world_cam;
  T_map_cam.translation() -= map.origin;
  viewed_.AddView(map.camera, T_map_cam, map.tsdf, options_.min_weight);
  model_.Observe(depth, confidence, map.camera);
}

ViewDecision Inspection::Next(const InspectedMap& map, const Eigen::Vector3d& position, int index,
                              const ViewPlannerOptions& options, StereoConfidenceModel* fitted) const {
  // The best confidence comes from the map as it is now, the response from every frame recorded.
  StereoConfidenceModel model = model_;
  model.FitBest(map.tsdf, options.min_weight);
  const ViewPlanner planner(map.tsdf, map.esdf, map.camera, options, model, &viewed_);
  const ViewDecision decision = planner.Next((position - map.origin).cast<float>(), index);
  if (fitted) *fitted = model;
  return decision;
}

void Inspection::Clear() {
  viewed_ = ViewedSpace(options_.viewed);
  model_ = StereoConfidenceModel();
}

}  // namespace confmap
