#include "confmap/jobs/frame_sources.h"

#include <climits>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "confmap/core/error.h"
#include "confmap/io/euroc.h"
#include "confmap/io/tum.h"

namespace confmap {
namespace {

cv::Mat ReadGrey(const std::string& path) {
  std::error_code ec;
  // Checked first so that OpenCV prints no warning of its own for a missing file.
  if (!std::filesystem::is_regular_file(path, ec)) Fail("{}: cannot read image (no such file)", path);
  cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) Fail("{}: cannot read image", path);
  return image;
}

// A PNG's size from its IHDR chunk (bytes 16–23, big-endian), without decoding it; none for
// anything else.
std::optional<cv::Size> PngSize(const std::string& path) {
  unsigned char head[24] = {};
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(head), sizeof(head))) return std::nullopt;
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(head, kSignature, 8) != 0 || std::memcmp(head + 12, "IHDR", 4) != 0) return std::nullopt;
  auto be32 = [&](int at) {
    return static_cast<uint32_t>(head[at]) << 24 | static_cast<uint32_t>(head[at + 1]) << 16 |
           static_cast<uint32_t>(head[at + 2]) << 8 | static_cast<uint32_t>(head[at + 3]);
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w > static_cast<uint32_t>(INT32_MAX) || h > static_cast<uint32_t>(INT32_MAX)) return cv::Size(-1, -1);
  return cv::Size(static_cast<int>(w), static_cast<int>(h));
}

cv::Mat ReadGrey(const std::string& path, const cv::Size& size, const std::string& calibration) {
  // A PNG of the wrong size is refused from its header: a 30000×30000 image would otherwise be
  // decoded (900 MB) before it could be refused.
  if (const std::optional<cv::Size> header = PngSize(path); header && *header != size)
    Fail("{}: image is {}x{}, {} says {}x{}", path, header->width, header->height, calibration, size.width, size.height);
  cv::Mat image = ReadGrey(path);
  if (image.size() != size)
    Fail("{}: image is {}x{}, {} says {}x{}", path, image.cols, image.rows, calibration, size.width, size.height);
  return image;
}

// T_world_cam0 of every frame, all checked before anything is written. EuRoC's ground truth is the
// body (IMU) pose: T_world_cam0 = T_world_body · T_cam0_imu⁻¹.
std::vector<Transform> Cam0Poses(const EurocDataset& data, const StereoCalibration& calibration, const std::string& poses_path,
                                 const std::vector<const EurocFrame*>& frames) {
  std::vector<StampedPose> trajectory;
  std::string pose_source = data.root + "/mav0/state_groundtruth_estimate0/data.csv";
  if (!poses_path.empty()) {
    trajectory = ReadTumTrajectory(poses_path);
    pose_source = poses_path;
  } else if (data.ground_truth_body.empty()) {
    Fail("{}: no ground truth (mav0/state_groundtruth_estimate0/data.csv); give a trajectory with --poses", data.root);
  } else if (!calibration.T_cam0_imu) {
    Fail("{}: gives no camera-to-IMU transform (T_cam_imu), which the body-frame ground truth of {} needs; add it "
         "or give cam0 poses with --poses",
         calibration.source, data.root);
  } else {
    const Transform T_imu_cam0 = calibration.T_cam0_imu->inverse();
    for (const StampedPose& p : data.ground_truth_body) trajectory.push_back({p.time, p.T_world_frame * T_imu_cam0});
  }
  std::vector<Transform> poses;
  for (const EurocFrame* f : frames) poses.push_back(InterpolatePose(trajectory, f->stamp_ns * 1e-9, pose_source, 1e-3));
  return poses;
}

// The depth camera: the options' intrinsics at the size of the first depth image (every later one
// must match it).
PinholeCamera DepthCamera(const TumOptions& options, const TumFrame& first_frame) {
  const cv::Mat first = cv::imread(first_frame.depth_path, cv::IMREAD_ANYDEPTH);
  if (first.empty()) Fail("{}: cannot read depth image", first_frame.depth_path);
  PinholeCamera camera{options.fx, options.fy, options.cx, options.cy, first.cols, first.rows};
  camera.Validate("camera");
  return camera;
}

DepthFrame ReadTumFrame(const TumFrame& f, double depth_scale, const PinholeCamera& camera) {
  DepthFrame frame;
  frame.depth = ReadDepthPng(f.depth_path, depth_scale, camera.width, camera.height);
  if (!f.confidence_path.empty()) frame.confidence = ReadConfidencePng(f.confidence_path, camera.width, camera.height);
  if (!f.intensity_path.empty()) {
    frame.intensity = cv::imread(f.intensity_path, cv::IMREAD_GRAYSCALE);
    if (frame.intensity.empty()) Fail("{}: cannot read image", f.intensity_path);
    if (frame.intensity.size() != frame.depth.size())
      Fail("{}: image is {}x{}, expected {}x{} like the depth", f.intensity_path, frame.intensity.cols,
           frame.intensity.rows, camera.width, camera.height);
  }
  return frame;
}

}  // namespace

void TumOptions::Validate() const {
  if (path.empty()) Fail("--tum: a TUM RGB-D folder is required");
  for (auto [value, name] : {std::pair{fx, "--fx"}, std::pair{fy, "--fy"}, std::pair{cx, "--cx"}, std::pair{cy, "--cy"}})
    if (std::isnan(value)) Fail("{}: is required (camera intrinsics, pixels)", name);
  for (auto [value, name] : {std::pair{fx, "--fx"}, std::pair{fy, "--fy"}})
    if (!(std::isfinite(value) && value > 0)) Fail("{}: must be a positive focal length in pixels, got {}", name, value);
  for (auto [value, name] : {std::pair{cx, "--cx"}, std::pair{cy, "--cy"}})
    if (!(std::isfinite(value) && value >= 0)) Fail("{}: must be a principal point coordinate in pixels, got {}", name, value);
  if (!(depth_scale > 0)) Fail("--depth-scale: must be positive, got {}", depth_scale);
  if (!(max_time_difference > 0)) Fail("tum.max_time_difference: must be positive, got {}", max_time_difference);
}

std::vector<std::size_t> SelectFrameIndices(std::size_t frames, int frame_step, int max_frames) {
  std::vector<std::size_t> selected;
  for (std::size_t i = 0; i < frames; i += static_cast<std::size_t>(std::max(frame_step, 1))) {
    if (max_frames > 0 && static_cast<int>(selected.size()) >= max_frames) break;
    selected.push_back(i);
  }
  return selected;
}

StereoSequence ReadEurocSequence(const std::string& dataset, const std::string& calib, const std::string& poses,
                                 int frame_step, int max_frames) {
  const auto data = std::make_shared<const EurocDataset>(ReadEuroc(dataset));
  StereoSequence sequence;
  sequence.calibration = calib.empty() ? data->calibration : LoadStereoCalibration(calib);
  std::vector<const EurocFrame*> frames;
  for (std::size_t i : SelectFrameIndices(data->frames.size(), frame_step, max_frames)) frames.push_back(&data->frames[i]);
  if (frames.empty()) Fail("{}: no frames to map", dataset);
  sequence.T_world_cam0 = Cam0Poses(*data, sequence.calibration, poses, frames);
  for (const EurocFrame* f : frames) sequence.times.push_back(f->stamp_ns * 1e-9);
  sequence.size = sequence.calibration.cam0.size.empty() ? ReadGrey(frames.front()->left_path).size()
                                                         : sequence.calibration.cam0.size;
  const std::string source = sequence.calibration.source;
  const cv::Size size = sequence.size;
  sequence.read = [data, frames, source, size](std::size_t i, cv::Mat& left, cv::Mat& right) {
    left = ReadGrey(frames[i]->left_path, size, source);
    right = ReadGrey(frames[i]->right_path, size, source);
  };
  sequence.ground_truth_mesh = data->ground_truth_mesh;
  return sequence;
}

DepthSequence ReadTumDepthSequence(const TumOptions& options, int frame_step, int max_frames) {
  options.Validate();
  int skipped = 0;
  const std::vector<TumFrame> all = ReadTumRgbd(options.path, options.max_time_difference, &skipped);
  if (skipped > 0) spdlog::warn("{}: {} depth images have no pose within {} s and are skipped", options.path, skipped,
                                options.max_time_difference);
  auto frames = std::make_shared<std::vector<TumFrame>>();
  for (std::size_t i : SelectFrameIndices(all.size(), frame_step, max_frames)) frames->push_back(all[i]);
  if (frames->empty()) Fail("{}: no depth frames to map", options.path);
  DepthSequence sequence;
  sequence.camera = DepthCamera(options, frames->front());
  for (const TumFrame& f : *frames) {
    sequence.T_world_cam.push_back(f.T_world_cam);
    sequence.times.push_back(f.time);
  }
  sequence.read = [frames, scale = options.depth_scale, camera = sequence.camera](std::size_t i) {
    return ReadTumFrame((*frames)[i], scale, camera);
  };
  // A simulated folder carries its truth (the part its frames saw, else all of it).
  for (const char* name : {"ground_truth_mesh_visible.ply", "ground_truth_mesh.ply"}) {
    const std::filesystem::path beside = std::filesystem::path(options.path) / name;
    if (std::filesystem::is_regular_file(beside)) {
      sequence.ground_truth_mesh = beside.string();
      break;
    }
  }
  return sequence;
}

}  // namespace confmap
