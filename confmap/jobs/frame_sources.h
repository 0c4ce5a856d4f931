// The frame sources of the sequence job (dataset_run.h): what a sequence of stereo pairs or of
// depth images looks like to the one frame loop, and the folder readers that make them (an
// EuRoC/ASL stereo folder, a TUM RGB-D depth folder; bags come from ros/, the simulator's frames
// from jobs/explore). Owns: choosing the frames (frame_step, max_frames), their poses and stamps,
// and reading one frame's images on demand. Does not own: the loop, the map or any output.
#pragma once

#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "confmap/core/camera.h"
#include "confmap/stereo/calibration.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

// A stereo sequence from any source, as a run maps it.
struct StereoSequence {
  StereoCalibration calibration;        // the raw rig (StereoRig::From decides whether to rectify)
  cv::Size size;                        // raw image size
  std::vector<Transform> T_world_cam0;  // one per frame
  std::vector<double> times;            // seconds, one per frame
  // Reads frame i's raw pair as 8-bit grey; called for i = 0, 1, … in order, once each, one call
  // at a time, on a reader thread (not the caller's).
  std::function<void(std::size_t i, cv::Mat& left, cv::Mat& right)> read;
  std::string ground_truth_mesh;        // empty: no accuracy figures
};

// Depth frames from any source (a depth camera's bag, a TUM folder), in time order.
struct DepthSequence {
  PinholeCamera camera;                  // of the depth images
  std::vector<Transform> T_world_cam;    // the depth camera's pose at each frame
  std::vector<double> times;             // seconds
  // Frame i's depth (CV_32F metres), confidence (CV_32F in [0, 1], or empty) and intensity (or
  // empty); called for i = 0, 1, … in order, once each, one call at a time, on a reader thread.
  // Throws confmap::Error naming the file or message.
  std::function<DepthFrame(std::size_t i)> read;
  // What the frames read so far held wrong (NaN depth, out-of-range confidence), as metrics.json's
  // `depth_input` object; empty = nothing counted.
  std::function<nlohmann::json()> input_counts;
  std::string ground_truth_mesh;         // PLY to score the mesh against; empty = none
};

// A TUM RGB-D folder as the input of a run (`confmap fuse-depth`): depth.txt and groundtruth.txt,
// rgb.txt and confidence.txt (16-bit PNG, value / 65535) where it has them.
struct TumOptions {
  std::string path;             // the folder; empty = the run reads another input
  double fx = NAN, fy = NAN;    // pixels; required
  double cx = NAN, cy = NAN;    // pixels; required
  double depth_scale = 5000;    // depth PNG value per metre (TUM: 5000)
  double max_time_difference = 0.02;  // seconds between a depth image and its pose

  void Validate() const;
};

template <class V>
void VisitFields(V& v, TumOptions& o) {
  v("path", o.path);
  v("fx", o.fx);
  v("fy", o.fy);
  v("cx", o.cx);
  v("cy", o.cy);
  v("depth_scale", o.depth_scale);
  v("max_time_difference", o.max_time_difference);
}

// Which frames of a sequence a run uses: every frame_step-th, at most max_frames (0 = all).
std::vector<std::size_t> SelectFrameIndices(std::size_t frames, int frame_step, int max_frames);

// The frames of an EuRoC/ASL folder with the calibration `calib` (empty = its sensor.yaml files)
// and cam0 poses from `poses` (a TUM trajectory; empty = the folder's body ground truth composed
// with T_cam0_imu), every pose checked before anything is read.
StereoSequence ReadEurocSequence(const std::string& dataset, const std::string& calib, const std::string& poses,
                                 int frame_step, int max_frames);

// The frames of a TUM folder (confidence.txt's images where it has one), with its ground-truth
// mesh where a simulated folder carries one.
DepthSequence ReadTumDepthSequence(const TumOptions& options, int frame_step, int max_frames);

}  // namespace confmap
