// Reading EuRoC/ASL-layout stereo data sets (`mav0/cam0`, `mav0/cam1`, ground truth) and the
// pose interpolation every data set needs. Owns: parsing `data.csv` and `sensor.yaml`, pairing
// left and right frames, the rig calibration they imply, and poses at frame times from the ground
// truth or a TUM trajectory. Does not own: rectification (stereo/) or image decoding beyond
// reading paths.
#pragma once

#include <string>
#include <vector>

#include "confmap/io/tum.h"
#include "confmap/stereo/calibration.h"

namespace confmap {

struct EurocFrame {
  int64_t stamp_ns = 0;
  std::string left_path, right_path;
};

struct EurocDataset {
  std::string root;                  // the folder holding mav0/
  std::vector<EurocFrame> frames;    // paired left/right frames in time order
  StereoCalibration calibration;     // from the two sensor.yaml files; T_cam0_imu = cam0's T_BS⁻¹
  std::vector<StampedPose> ground_truth_body;  // T_world_body, seconds; empty if none
  std::string ground_truth_mesh;     // a ground-truth mesh beside mav0/, if the folder has one
};

// Reads `dir` (the folder containing mav0/, or mav0/ itself). Throws naming the file and what is
// wrong: a missing camera, a data.csv line that does not parse, left frames without a right frame
// at the same time (±1 ms), a sensor.yaml missing a field.
EurocDataset ReadEuroc(const std::string& dir);

// The pose at `time` (seconds), interpolated (linear / slerp) between the neighbouring poses;
// throws naming `source` if the trajectory does not cover `time` (± `slack` seconds).
Transform InterpolatePose(const std::vector<StampedPose>& poses, double time, const std::string& source,
                          double slack = 0.0);

}  // namespace confmap
