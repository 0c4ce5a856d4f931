// Reading the TUM RGB-D layout (`depth.txt`, `rgb.txt`, `groundtruth.txt`, 16-bit depth PNGs)
// and TUM-format trajectories (`t tx ty tz qx qy qz qw`, camera-to-world). Owns: parsing with
// errors that name the file and line, and associating frames with poses by nearest timestamp.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "confmap/core/camera.h"

namespace confmap {

// A timed pose of one frame in the world, T_world_frame: cam0 for a TUM trajectory given to a run,
// the body (IMU) for EuRoC's ground truth, the images' or the body's frame for a bag's poses. The
// code that reads a trajectory says which.
struct StampedPose {
  double time = 0;  // seconds
  Transform T_world_frame = Transform::Identity();
};

// Throws on a line that does not parse or a quaternion that is NaN or not of unit length (±1e-3).
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);

void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

struct StampedFile {
  double time = 0;
  std::string path;  // absolute, or relative to the current directory
};

// A `t filename` list such as depth.txt or rgb.txt; filenames are resolved against the list's folder.
std::vector<StampedFile> ReadTumFileList(const std::string& path);

struct TumFrame {
  double time = 0;
  std::string depth_path;
  std::string intensity_path;   // empty when the sequence has no rgb.txt
  std::string confidence_path;  // empty when it has no confidence.txt (confmap's own addition)
  Transform T_world_cam;
};

// Frames of `dir`: every depth image with a ground-truth pose within `max_dt` seconds (the
// nearest one), and the nearest rgb image within `max_dt` if rgb.txt exists, and likewise the
// nearest confidence image if confidence.txt exists (a list like depth.txt of 16-bit PNGs holding
// the depth's confidence × 65535; not part of TUM's layout). Depth images with no pose that close
// are skipped, and counted in `skipped` if given.
std::vector<TumFrame> ReadTumRgbd(const std::string& dir, double max_dt = 0.02, int* skipped = nullptr);

// A 16-bit depth PNG in metres (value / scale; 0 = invalid), checked against the expected size.
cv::Mat ReadDepthPng(const std::string& path, double scale, int width, int height);

// A confidence PNG of confidence.txt: 16-bit, value / 65535, as CV_32F in [0, 1].
cv::Mat ReadConfidencePng(const std::string& path, int width, int height);

}  // namespace confmap
