// ROS 1 bags in and out of confmap, with no master: `confmap run --bag` and `confmap simulate
// --format rosbag`. Owns: finding the stereo, camera_info and pose topics, pairing left and right
// images by stamp, poses from a pose topic or the TF tree at each image stamp, and writing a
// simulated sequence as a bag. Does not own: the frame loop and outputs (jobs/dataset_run.h).
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "confmap/jobs/dataset_run.h"
#include "confmap/sim/dataset.h"

namespace confmap::ros1 {

// The sequence `options.bag` describes, ready for MapSequence: pairs whose stamps differ by at most
// max_pair_dt, every frame_step-th, at most max_frames, each with a pose interpolated (slerp) to
// its stamp; a pair outside the poses' time span is skipped and counted. The camera comes from the
// camera_info topics beside the image topics (`/a/left/image_raw` → `/a/left/camera_info`) unless
// `options.calib` names a calibration file. Poses whose child frame is not the images' frame are
// taken as body poses and composed with the calibration's T_cam0_imu when it has one.
// `report` receives the bag's topics and counts. Throws confmap::Error naming the bag and topic:
// a missing topic (with the bag's topics), a wrong message type, no pair within the poses, or a
// bag that cannot be read.
StereoSequence ReadBagSequence(const RunOptions& options, nlohmann::json& report);

// The depth sequence of options.bag.depth_topic, ready for MapSequence: every frame_step-th
// depth image with a pose, at most max_frames, each with the confidence image of its stamp (within
// max_pair_dt) when confidence_topic is given, else with the DepthConsistencyConfidence stand-in
// (said once in the log). The camera comes from the camera_info beside the depth topic. Poses are
// of the depth images' frame_id: through TF (tf_parent → that frame) or, from a pose topic of
// another frame, composed with the bag's TF from that frame to the depth's. Throws confmap::Error
// naming the bag and topic for a missing topic or camera_info, a wrong message type, an unknown
// encoding, or a depth or confidence image whose size is not the camera's. `report` receives the
// bag's topics and counts; the sequence's input_counts say what the frames read so far held wrong
// (NaN depth, out-of-range confidence).
DepthSequence ReadBagDepthSequence(const RunOptions& options, nlohmann::json& report);

// `confmap run --bag`: ReadBagSequence (with bag.depth_topic, ReadBagDepthSequence), then
// MapSequence into `out_dir`.
nlohmann::json RunBag(const RunOptions& options, const std::string& out_dir);

// The topics a simulated bag holds.
struct SimulatedBagTopics {
  static constexpr const char* kLeftImage = "/stereo/left/image_raw";
  static constexpr const char* kRightImage = "/stereo/right/image_raw";
  static constexpr const char* kLeftInfo = "/stereo/left/camera_info";
  static constexpr const char* kRightInfo = "/stereo/right/camera_info";
  static constexpr const char* kOdometry = "/odom";
  // With depth_sensor.enabled (simulate --with-depth): the depth camera's topics.
  static constexpr const char* kDepthImage = "/depth/image";
  static constexpr const char* kDepthInfo = "/depth/camera_info";
  static constexpr const char* kConfidence = "/confidence/image";
  static constexpr const char* kDepthFrame = "depth_camera_optical";  // when not registered to the left camera
  static constexpr const char* kWorldFrame = "world";
  static constexpr const char* kLeftFrame = "left_camera_optical";
  static constexpr const char* kRightFrame = "right_camera_optical";
};

// Writes the simulation as OUT/sequence.bag (mono8 images, rectified camera_info, nav_msgs/Odometry
// of the left camera on /odom and the same pose on /tf), beside the ground-truth meshes and
// simulation.yaml of the other layouts. With depth_sensor.enabled also the depth sensor's depth
// (32FC1 metres or 16UC1 millimetres), its camera_info and its confidence (32FC1, unit or zed),
// in the left camera's frame or, for a depth camera of its own, in kDepthFrame with the rig's
// transform on /tf_static. The bag is written under a temporary name and renamed.
sim::DatasetPaths WriteSimulationBag(const sim::Simulation& sim, const sim::SimulatorOptions& options,
                                     const std::string& out_dir, const sim::Progress& progress = {});

}  // namespace confmap::ros1
