#include "confmap/io/tum.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {
namespace {

// Calls fn(line_number, words) for every line that is neither empty nor a '#' comment.
template <typename Fn>
void ForEachDataLine(const std::string& path, Fn fn) {
  std::ifstream in(path);
  if (!in) Fail("{}: cannot open file", path);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream words(line);
    fn(number, words, line);
  }
}

template <typename T>
std::size_t Nearest(const std::vector<T>& sorted, double time) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), time, [](const T& a, double t) { return a.time < t; });
  if (it == sorted.end()) return sorted.size() - 1;
  if (it == sorted.begin()) return 0;
  auto prev = std::prev(it);
  return static_cast<std::size_t>((time - prev->time <= it->time - time ? prev : it) - sorted.begin());
}

}  // namespace

std::vector<StampedPose> ReadTumTrajectory(const std::string& path) {
  std::vector<StampedPose> poses;
  ForEachDataLine(path, [&](int number, std::istringstream& words, const std::string& line) {
    double v[8];
    std::string word;
    for (double& x : v) {
      char* end = nullptr;
      if (!(words >> word) || (x = std::strtod(word.c_str(), &end), *end != '\0'))
        Fail("{}:{}: expected 't tx ty tz qx qy qz qw', got '{}'", path, number, line);
    }
    for (double x : v)
      if (!std::isfinite(x)) Fail("{}:{}: value is not finite: '{}'", path, number, line);
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      Fail("{}:{}: quaternion is not of unit length (norm {:.6f})", path, number, q.norm());
    StampedPose pose;
    pose.time = v[0];
    pose.T_world_frame = Transform::Identity();
    pose.T_world_frame.linear() = q.normalized().toRotationMatrix();
    pose.T_world_frame.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(pose);
  });
  std::stable_sort(poses.begin(), poses.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return poses;
}

void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# timestamp tx ty tz qx qy qz qw\n" << std::setprecision(9);
    for (const auto& p : poses) {
      const Eigen::Quaterniond q(p.T_world_frame.rotation());
      const Eigen::Vector3d t = p.T_world_frame.translation();
      out << std::fixed << std::setprecision(6) << p.time << std::setprecision(9) << ' ' << t.x() << ' ' << t.y() << ' '
          << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
    }
  });
}

std::vector<StampedFile> ReadTumFileList(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<StampedFile> files;
  ForEachDataLine(path, [&](int number, std::istringstream& words, const std::string& line) {
    StampedFile f;
    std::string name;
    if (!(words >> f.time >> name)) Fail("{}:{}: expected 'timestamp filename', got '{}'", path, number, line);
    f.path = (folder / name).string();
    files.push_back(f);
  });
  std::stable_sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return files;
}

std::vector<TumFrame> ReadTumRgbd(const std::string& dir, double max_dt, int* skipped) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) Fail("{}: not a folder", dir);
  const std::string depth_list = (fs::path(dir) / "depth.txt").string();
  const std::string gt = (fs::path(dir) / "groundtruth.txt").string();
  if (!fs::exists(depth_list)) Fail("{}: missing depth.txt", dir);
  if (!fs::exists(gt)) Fail("{}: missing groundtruth.txt", dir);
  const auto depth = ReadTumFileList(depth_list);
  const auto poses = ReadTumTrajectory(gt);
  if (depth.empty()) Fail("{}: no depth images listed", depth_list);
  if (poses.empty()) Fail("{}: no poses", gt);
  std::vector<StampedFile> rgb;
  const std::string rgb_list = (fs::path(dir) / "rgb.txt").string();
  if (fs::exists(rgb_list)) rgb = ReadTumFileList(rgb_list);
  std::vector<StampedFile> confidence;
  const std::string confidence_list = (fs::path(dir) / "confidence.txt").string();
  if (fs::exists(confidence_list)) confidence = ReadTumFileList(confidence_list);
  std::vector<TumFrame> frames;
  int missing = 0;
  for (const auto& d : depth) {
    const StampedPose& pose = poses[Nearest(poses, d.time)];
    if (std::abs(pose.time - d.time) > max_dt) {
      ++missing;
      continue;
    }
    TumFrame frame;
    frame.time = d.time;
    frame.depth_path = d.path;
    frame.T_world_cam = pose.T_world_frame;
    if (!rgb.empty()) {
      const StampedFile& r = rgb[Nearest(rgb, d.time)];
      if (std::abs(r.time - d.time) <= max_dt) frame.intensity_path = r.path;
    }
    if (!confidence.empty()) {
      const StampedFile& c = confidence[Nearest(confidence, d.time)];
      if (std::abs(c.time - d.time) <= max_dt) frame.confidence_path = c.path;
    }
    frames.push_back(frame);
  }
  if (frames.empty()) Fail("{}: no depth image has a ground-truth pose within {} s", dir, max_dt);
  if (skipped) *skipped = missing;
  return frames;
}

cv::Mat ReadDepthPng(const std::string& path, double scale, int width, int height) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_ANYDEPTH);
  if (raw.empty()) Fail("{}: cannot read depth image", path);
  if (raw.type() != CV_16U) Fail("{}: expected a 16-bit single-channel depth PNG", path);
  if (raw.cols != width || raw.rows != height)
    Fail("{}: image is {}x{}, expected {}x{}", path, raw.cols, raw.rows, width, height);
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, 1.0 / scale);
  return depth;
}

cv::Mat ReadConfidencePng(const std::string& path, int width, int height) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_ANYDEPTH);
  if (raw.empty()) Fail("{}: cannot read confidence image", path);
  if (raw.type() != CV_16U) Fail("{}: expected a 16-bit single-channel confidence PNG (confidence x 65535)", path);
  if (raw.cols != width || raw.rows != height)
    Fail("{}: image is {}x{}, expected {}x{} like the depth", path, raw.cols, raw.rows, width, height);
  cv::Mat confidence;
  raw.convertTo(confidence, CV_32F, 1.0 / 65535.0);
  return confidence;
}

}  // namespace confmap
