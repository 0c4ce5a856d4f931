// The job behind `confmap stereo`: one stereo pair in (raw with a calibration, or already
// rectified with its focal length and baseline); its disparity, confidence and depth out, as data
// (PFM, 16-bit PNG, PLY points, NumPy for the network's outputs), pictures and stereo.json. Owns:
// the rig for the pair, the files and the summary. Does not own: matching or confidence
// (stereo/) or the pictures' look (viz/stereo_pictures.h).
#pragma once

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "confmap/pipeline/presets.h"
#include "confmap/stereo/stereo.h"
#include "confmap/stereo/stereo_rig.h"

namespace confmap {

struct StereoPairOptions {
  std::string left, right;      // the pair's images
  std::string calib;            // Kalibr or OpenCV calibration of a raw pair; empty = already rectified
  double fx = 0, baseline = 0;  // an already rectified pair's focal length (pixels) and baseline (m)
  double cx = NAN, cy = NAN;    // its principal point; NaN = the image centre
  StereoOptions options;
  Preset preset = kDefaultPreset;  // applied to `options` by the loader, echoed in config.yaml
  RectifyOptions rectify;
  std::string out;              // the output folder
};

// Matches the pair and writes OUT/disparity.pfm, disparity.png (×256), confidence.png (×65535),
// confidence_color.png, depth.pfm, panel.png, points.ply, config.yaml and stereo.json (with a
// calibration also left_rectified.png, with raft.save_network_outputs the network's .npy files).
// Returns stereo.json's summary. Throws confmap::Error naming the file or option at fault.
nlohmann::json RunStereoPair(const StereoPairOptions& options);

}  // namespace confmap
