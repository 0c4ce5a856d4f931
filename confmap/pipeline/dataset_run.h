// The main job behind `confmap run`: an EuRoC-layout stereo data set and poses in; a mesh,
// confidence-coloured surface voxels, pictures, the effective config and metrics out. Owns: the
// frame loop around the Mapper (read, rectify, fuse), the output folder and every figure in
// metrics.json, including accuracy and confidence quality where the data set has ground truth.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "confmap/pipeline/mapper.h"
#include "confmap/stereo/rectifier.h"

namespace confmap {

struct EvaluationOptions {
  float tolerance = 0.05f;        // metres: completeness counts truth within this of the mesh
  float sample_spacing = 0.02f;   // metres between truth surface samples
};

template <class V>
void VisitFields(V& v, EvaluationOptions& o) {
  v("tolerance", o.tolerance);
  v("sample_spacing", o.sample_spacing);
}

struct RunOptions {
  std::string dataset;         // EuRoC/ASL folder (holding mav0/)
  std::string calib;           // Kalibr camchain or OpenCV stereo YAML/XML; empty = the sensor.yaml files
  std::string poses;           // TUM trajectory of cam0; empty = the data set's ground truth
  int max_frames = 0;          // 0 = all
  int frame_step = 1;          // use every n-th frame
  int render_width = 1600;     // pixels of top.png / side.png
  RectifyOptions rectify;
  MapperOptions mapper;
  EvaluationOptions evaluation;

  void Validate() const;
};

template <class V>
void VisitFields(V& v, RunOptions& o) {
  v("dataset", o.dataset);
  v("calib", o.calib);
  v("poses", o.poses);
  v("max_frames", o.max_frames);
  v("frame_step", o.frame_step);
  v("render_width", o.render_width);
  v("rectify", o.rectify);
  v("mapper", o.mapper);
  v("evaluation", o.evaluation);
}

// Runs the job, writing OUT/mesh.ply, surface_voxels.ply, top.png, side.png, config.yaml (with the
// ESDF enabled also esdf.ply and esdf_slice.png) and, last,
// metrics.json (so a folder with metrics.json is complete). Ground truth is EuRoC's body pose,
// composed with the calibration's T_cam0_imu; docs/frames.md spells out the frames. Returns the metrics; the surface voxels
// (with their `confidence` property) go to `surface_voxels` if given.
nlohmann::json RunDataset(const RunOptions& options, const std::string& out_dir, PointCloud* surface_voxels = nullptr);

}  // namespace confmap
