// ROS 1 bags in and out of confmap, with no master: `confmap run --bag` and `confmap simulate
// --format rosbag`. Owns: finding the stereo, camera_info and pose topics, pairing left and right
// images by stamp, poses from a pose topic or the TF tree at each image stamp, and writing a
// simulated sequence as a bag. Does not own: the frame loop and outputs (pipeline/dataset_run.h).
#pragma once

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

// `confmap run --bag`: ReadBagSequence, then MapSequence into `out_dir`.
nlohmann::json RunBag(const RunOptions& options, const std::string& out_dir);

// The topics a simulated bag holds.
struct SimulatedBagTopics {
  static constexpr const char* kLeftImage = "/stereo/left/image_raw";
  static constexpr const char* kRightImage = "/stereo/right/image_raw";
  static constexpr const char* kLeftInfo = "/stereo/left/camera_info";
  static constexpr const char* kRightInfo = "/stereo/right/camera_info";
  static constexpr const char* kOdometry = "/odom";
  static constexpr const char* kWorldFrame = "world";
  static constexpr const char* kLeftFrame = "left_camera_optical";
  static constexpr const char* kRightFrame = "right_camera_optical";
};

// Writes the simulation as OUT/sequence.bag (mono8 images, rectified camera_info, nav_msgs/Odometry
// of the left camera on /odom and the same pose on /tf), beside the ground-truth meshes and
// simulation.yaml of the other layouts. The bag is written under a temporary name and renamed.
sim::DatasetPaths WriteSimulationBag(const sim::Simulation& sim, const sim::SimulatorOptions& options,
                                     const std::string& out_dir, const sim::Progress& progress = {});

}  // namespace confmap::ros1
