// The planning state of one inspection, as explore, the ROS node and Python keep it: the space the
// flown views looked through (ViewedSpace) and the pixel confidence they got (StereoConfidenceModel),
// and from them the next view on the map so far (ViewPlanner), with the model fitted to that map.
// Owns: recording a flown view and a decision, taking world poses into the map's frame, where the
// layers are. Does not own: the map or bringing its ESDF up to date (pipeline/), nor flying the views.
#pragma once

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/esdf/esdf_layer.h"
#include "confmap/plan/confidence_model.h"
#include "confmap/plan/view_planner.h"
#include "confmap/plan/viewed_space.h"
#include "confmap/tsdf/tsdf_layer.h"

namespace confmap {

// The map a decision is made on: its layers (the ESDF up to date), its camera, and the world
// position of its (0, 0, 0).
struct InspectedMap {
  const TsdfLayer& tsdf;
  const EsdfLayer& esdf;
  const PinholeCamera& camera;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

class Inspection {
 public:
  explicit Inspection(const ViewPlannerOptions& options = {});

  // A view flown from T_world_cam whose frame the map has fused: the space it looked through, and
  // the confidence its pixels got (depth CV_32F metres where they reached the map, and their
  // confidence; empty images, as a depth input's, teach the model nothing).
  void RecordView(const InspectedMap& map, const Transform& T_world_cam, const cv::Mat& depth, const cv::Mat& confidence);

  // The next view from `position` (world metres) under `options` (the inspection's, or narrower
  // ones for this decision, such as a dive's heights); `index` varies the candidates reproducibly.
  // The decision is in the map's frame, as the layers (add map.origin, in double, for the world's:
  // float world coordinates of a survey kilometres out would lose its centimetres); `fitted`, if
  // given, receives the confidence model as fitted to the map.
  ViewDecision Next(const InspectedMap& map, const Eigen::Vector3d& position, int index, const ViewPlannerOptions& options,
                    StereoConfidenceModel* fitted = nullptr) const;
  ViewDecision Next(const InspectedMap& map, const Eigen::Vector3d& position, int index,
                    StereoConfidenceModel* fitted = nullptr) const {
    return Next(map, position, index, options_, fitted);
  }

  // Forgets every view recorded (the map was cleared).
  void Clear();

  const ViewPlannerOptions& options() const { return options_; }
  const ViewedSpace& viewed() const { return viewed_; }
  const StereoConfidenceModel& model() const { return model_; }

 private:
  ViewPlannerOptions options_;
  ViewedSpace viewed_;
  StereoConfidenceModel model_;
};

}  // namespace confmap
