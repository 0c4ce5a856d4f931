#include "confmap/jobs/stereo_pair.h"

#include <cmath>
#include <utility>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "confmap/core/atomic_file.h"
#include "confmap/core/colormap.h"
#include "confmap/core/error.h"
#include "confmap/core/npy.h"
#include "confmap/core/options.h"
#include "confmap/core/parallel.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/stereo_evaluation.h"
#include "confmap/stereo/calibration.h"
#include "confmap/stereo/pfm.h"
#include "confmap/viz/map_render.h"
#include "confmap/viz/stereo_pictures.h"

namespace confmap {
namespace {

// The calibrated rig, or an already rectified one from --fx and --baseline.
StereoRig StereoRigOf(const StereoPairOptions& a, cv::Size size) {
  if (!a.calib.empty()) return StereoRig::From(LoadStereoCalibration(a.calib), size, a.rectify);
  if (!(a.fx > 0) || !(a.baseline > 0))
    Fail("stereo: give --calib FILE, or --fx and --baseline (positive) for an already rectified pair");
  const PinholeCamera camera{a.fx, a.fx, std::isnan(a.cx) ? (size.width - 1) / 2.0 : a.cx,
                             std::isnan(a.cy) ? (size.height - 1) / 2.0 : a.cy, size.width, size.height};
  return StereoRig::Rectified(camera, a.baseline);
}

// The pair as read, checked to be of one size and channel count.
std::pair<cv::Mat, cv::Mat> ReadPair(const StereoPairOptions& a) {
  cv::Mat left = ReadStereoImage(a.left), right = ReadStereoImage(a.right);
  if (left.size() != right.size())
    Fail("{}: the right image is {}x{} but the left image {} is {}x{}", a.right, right.cols, right.rows, a.left,
         left.cols, left.rows);
  if (left.channels() != right.channels())
    Fail("{}: the right image has {} channels but the left image {} has {}", a.right, right.channels(), a.left,
         left.channels());
  return {left, right};
}

// The images of the frame: disparity, confidence and depth as data and pictures, the network's
// outputs when asked for.
void WriteImages(const std::string& dir, const StereoPairOptions& a, const StereoDepth& stereo, const cv::Mat& left,
                 const StereoFrame& frame) {
  WritePfm(dir + "disparity.pfm", frame.disparity);
  WritePng(dir + "disparity.png", Fixed16(frame.disparity, 256.0f));
  WritePng(dir + "confidence.png", Fixed16(frame.confidence, 65535.0f));
  WritePng(dir + "confidence_color.png", FalseColour(frame.confidence, 0.0f, 1.0f));
  WritePfm(dir + "depth.pfm", frame.depth);
  if (!a.calib.empty()) WritePng(dir + "left_rectified.png", left);
  if (const auto* raft = dynamic_cast<const RaftMatcher*>(&stereo.matcher()); raft && a.options.raft.save_network_outputs) {
    WriteNpy(dir + "flow.npy", raft->last_outputs().flow);
    WriteNpy(dir + "fmap_left.npy", raft->last_outputs().fmap_left);
    WriteNpy(dir + "fmap_right.npy", raft->last_outputs().fmap_right);
  }
  WritePng(dir + "panel.png", StereoPanel(left, frame.disparity, frame.confidence, frame.depth));
}

}  // namespace

nlohmann::json RunStereoPair(const StereoPairOptions& a) {
  const StereoOptions& options = a.options;
  CheckPresetInputs(a.preset, options, "raft.weights");
  if (options.threads > 0) cv::setNumThreads(ResolveThreadCount(options.threads));
  auto [left, right] = ReadPair(a);
  const StereoRig rig = StereoRigOf(a, left.size());
  std::tie(left, right) = rig.Rectify(left, right);
  const PinholeCamera& camera = rig.camera();

  EnsureDirectory(a.out);
  StereoDepth stereo(options);
  const StereoFrame frame = stereo.Compute(left, right, camera.fx, rig.baseline());
  const std::string dir = a.out + "/";
  WriteImages(dir, a, stereo, left, frame);
  const std::vector<StereoPoint> points = BackProject(frame.depth, frame.confidence, camera);
  PointCloud cloud = ToPointCloud(points);
  for (const StereoPoint& p : points) cloud.colors.push_back(Vibgyor(std::isnan(p.confidence) ? 0.0f : p.confidence, 0.0f, 1.0f));
  WritePly(dir + "points.ply", cloud);

  StereoOptions echoed = options;
  WriteTextFileAtomically(dir + "config.yaml", PresetYamlLine(a.preset) + OptionsToYaml(echoed));
  const nlohmann::json summary = {
      {"width", left.cols},
      {"height", left.rows},
      {"fx", camera.fx},
      {"cx", camera.cx},
      {"cy", camera.cy},
      {"baseline", rig.baseline()},
      {"disparity_pixels", cv::countNonZero(frame.disparity == frame.disparity)},
      {"depth_pixels", cv::countNonZero(frame.depth == frame.depth)},
      {"points", points.size()},
      {"matcher_ms", frame.matcher_ms},
      {"features_ms", frame.features_ms},
      {"confidence_ms", frame.confidence_ms},
      {"depth_ms", frame.depth_ms},
  };
  WriteTextFileAtomically(dir + "stereo.json", JsonFileText(summary));
  return summary;
}

}  // namespace confmap
