#include "ros/bag_run.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <cv_bridge/cv_bridge.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <spdlog/spdlog.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/io/euroc.h"
#include "confmap/pipeline/depth_input.h"
#include "ros/messages.h"

namespace confmap::ros1 {
namespace {

namespace fs = std::filesystem;
using TopicTypes = std::map<std::string, std::string>;  // topic → message type

constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kCameraInfo = "sensor_msgs/CameraInfo";
constexpr const char* kOdometry = "nav_msgs/Odometry";
constexpr const char* kPoseStamped = "geometry_msgs/PoseStamped";
constexpr const char* kTransformStamped = "geometry_msgs/TransformStamped";
constexpr const char* kTf = "tf2_msgs/TFMessage";

// Opens the bag for reading; a missing, truncated or corrupt file gets one line naming it.
std::unique_ptr<rosbag::Bag> OpenBag(const std::string& path) {
  if (!fs::is_regular_file(path)) Fail("{}: no such bag file", path);
  try {
    return std::make_unique<rosbag::Bag>(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    Fail("{}: not a readable ROS 1 bag ({})", path, e.what());
  }
}

TopicTypes Topics(const rosbag::Bag& bag) {
  rosbag::View view(bag);
  TopicTypes out;
  for (const rosbag::ConnectionInfo* c : view.getConnections()) out[c->topic] = c->datatype;
  return out;
}

std::string Listing(const TopicTypes& topics) {
  std::string out;
  for (const auto& [topic, type] : topics) out += (out.empty() ? "" : ", ") + topic + " (" + type + ")";
  return out.empty() ? "no topics" : out;
}

// Throws unless `topic` is in the bag with one of `types`; returns its type.
std::string RequireTopic(const TopicTypes& topics, const std::string& bag, const std::string& topic,
                         const std::vector<std::string>& types) {
  const auto it = topics.find(topic);
  if (it == topics.end()) Fail("{}: no topic {} (the bag has: {})", bag, topic, Listing(topics));
  if (std::find(types.begin(), types.end(), it->second) == types.end()) {
    std::string expected;
    for (const std::string& t : types) expected += (expected.empty() ? "" : " or ") + t;
    Fail("{}: topic {} holds {}, expected {}", bag, topic, it->second, expected);
  }
  return it->second;
}

// `/a/left/image_raw` → `/a/left/camera_info` (the camera's namespace).
std::string CameraInfoTopic(const std::string& image_topic) {
  const std::size_t slash = image_topic.rfind('/');
  return (slash == std::string::npos ? std::string() : image_topic.substr(0, slash)) + "/camera_info";
}

bool ImageHeader(const rosbag::MessageInstance& m, std_msgs::Header& header) {
  if (const auto image = m.instantiate<sensor_msgs::Image>()) {
    header = image->header;
    return true;
  }
  if (const auto image = m.instantiate<sensor_msgs::CompressedImage>()) {
    header = image->header;
    return true;
  }
  return false;
}

cv::Mat DecodeImage(const rosbag::MessageInstance& m, const std::string& what) {
  if (const auto image = m.instantiate<sensor_msgs::Image>()) return ToGrey(*image, what);
  if (const auto image = m.instantiate<sensor_msgs::CompressedImage>()) return ToGrey(*image, what);
  Fail("{}: not an image message", what);
}

struct ImageIndex {
  std::vector<uint64_t> left, right;  // header stamps, ns, sorted
  std::string left_frame;             // frame_id of the left images
  cv::Size size;                      // of the first left image
};

ImageIndex IndexImages(const rosbag::Bag& bag, const BagOptions& o) {
  ImageIndex index;
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{o.left_topic, o.right_topic}));
  for (const rosbag::MessageInstance& m : view) {
    std_msgs::Header header;
    if (!ImageHeader(m, header)) continue;
    const bool left = m.getTopic() == o.left_topic;
    (left ? index.left : index.right).push_back(header.stamp.toNSec());
    if (left && index.size.empty()) {
      index.left_frame = header.frame_id;
      index.size = DecodeImage(m, o.path + ": " + o.left_topic).size();
    }
  }
  for (auto* stamps : {&index.left, &index.right}) {
    std::sort(stamps->begin(), stamps->end());
    stamps->erase(std::unique(stamps->begin(), stamps->end()), stamps->end());
  }
  return index;
}

// Each left stamp with the nearest unused right stamp within max_dt.
std::vector<std::pair<uint64_t, uint64_t>> PairStamps(const ImageIndex& index, double max_dt) {
  const auto max_ns = static_cast<int64_t>(std::llround(max_dt * 1e9));
  std::vector<std::pair<uint64_t, uint64_t>> pairs;
  std::set<uint64_t> used;
  for (uint64_t l : index.left) {
    auto it = std::lower_bound(index.right.begin(), index.right.end(), l);
    int64_t best = -1;
    for (auto c : {it, it == index.right.begin() ? it : std::prev(it)}) {
      if (c == index.right.end() || used.count(*c)) continue;
      const int64_t d = std::llabs(static_cast<int64_t>(*c) - static_cast<int64_t>(l));
      if (d <= max_ns && (best < 0 || d < std::llabs(best - static_cast<int64_t>(l)))) best = static_cast<int64_t>(*c);
    }
    if (best < 0) continue;
    used.insert(static_cast<uint64_t>(best));
    pairs.emplace_back(l, static_cast<uint64_t>(best));
  }
  return pairs;
}

StereoCalibration BagCalibration(const rosbag::Bag& bag, const TopicTypes& topics, const RunOptions& o) {
  if (!o.calib.empty()) return LoadStereoCalibration(o.calib);
  const std::string left_info = CameraInfoTopic(o.bag.left_topic), right_info = CameraInfoTopic(o.bag.right_topic);
  for (const std::string& topic : {left_info, right_info})
    if (!topics.count(topic))
      Fail("{}: no topic {} for the camera (the bag has: {}); give a calibration with --calib", o.bag.path, topic,
           Listing(topics));
  RequireTopic(topics, o.bag.path, left_info, {kCameraInfo});
  RequireTopic(topics, o.bag.path, right_info, {kCameraInfo});
  sensor_msgs::CameraInfo::ConstPtr left, right;
  rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{left_info, right_info}));
  for (const rosbag::MessageInstance& m : view) {
    auto& slot = m.getTopic() == left_info ? left : right;
    if (!slot) slot = m.instantiate<sensor_msgs::CameraInfo>();
    if (left && right) break;
  }
  if (!left || !right) Fail("{}: {} or {} holds no message", o.bag.path, left_info, right_info);
  return CalibrationFromCameraInfo(*left, *right, o.bag.path + ": " + left_info + " + " + right_info);
}

// T_world_child at image stamps, from a pose topic or the TF tree; nullopt outside its coverage.
class PoseLookup {
 public:
  PoseLookup(const rosbag::Bag& bag, const TopicTypes& topics, const BagOptions& o) : o_(o) {
    if (!o.pose_topic.empty() && (!o.tf_parent.empty() || !o.tf_child.empty()))
      Fail("{}: give poses with --pose-topic or with --tf-frames, not both", o.path);
    if (!o.pose_topic.empty()) {
      ReadPoseTopic(bag, topics);
    } else if (!o.tf_parent.empty() && !o.tf_child.empty()) {
      ReadTf(bag, topics);
    } else {
      Fail("{}: give poses with --pose-topic or --tf-frames PARENT CHILD", o.path);
    }
  }

  std::optional<Transform> At(uint64_t stamp_ns) const {
    ::ros::Time stamp;
    stamp.fromNSec(stamp_ns);
    const double t = stamp.toSec();  // as the pose stamps were converted
    if (tf_) {
      try {
        return FromTransform(tf_->lookupTransform(o_.tf_parent, o_.tf_child, stamp).transform);
      } catch (const tf2::ExtrapolationException&) {
        return std::nullopt;
      } catch (const tf2::TransformException& e) {
        Fail("{}: no TF chain from {} to {} ({})", o_.path, o_.tf_parent, o_.tf_child, e.what());
      }
    }
    if (poses_.empty() || t < poses_.front().time || t > poses_.back().time) return std::nullopt;
    if (AcrossARejectedPose(t)) return std::nullopt;
    return InterpolatePose(poses_, t, o_.path + ": " + o_.pose_topic);
  }
  const std::string& child_frame() const { return child_frame_; }
  std::size_t rejected() const { return rejected_; }  // poses skipped as not rigid
  std::string source() const { return tf_ ? "tf " + o_.tf_parent + " -> " + o_.tf_child : o_.pose_topic; }

 private:
  void ReadPoseTopic(const rosbag::Bag& bag, const TopicTypes& topics) {
    RequireTopic(topics, o_.path, o_.pose_topic, {kOdometry, kPoseStamped, kTransformStamped});
    rosbag::View view(bag, rosbag::TopicQuery(o_.pose_topic));
    // A pose that is not rigid (a zero or NaN quaternion) is skipped and counted, and the frames it
    // would have placed are not interpolated across it (AcrossARejectedPose).
    for (const rosbag::MessageInstance& m : view) {
      if (const auto odom = m.instantiate<nav_msgs::Odometry>()) {
        if (IsRigidPose(odom->pose.pose)) Add(odom->header.stamp, odom->child_frame_id, FromPose(odom->pose.pose));
        else Reject(odom->header.stamp);
      } else if (const auto pose = m.instantiate<geometry_msgs::PoseStamped>()) {
        if (IsRigidPose(pose->pose)) Add(pose->header.stamp, "", FromPose(pose->pose));
        else Reject(pose->header.stamp);
      } else if (const auto tf = m.instantiate<geometry_msgs::TransformStamped>()) {
        if (IsRigidPose(tf->transform)) Add(tf->header.stamp, tf->child_frame_id, FromTransform(tf->transform));
        else Reject(tf->header.stamp);
      }
    }
    std::sort(poses_.begin(), poses_.end(), [](const StampedPose& a, const StampedPose& b) { return a.time < b.time; });
    std::sort(rejected_times_.begin(), rejected_times_.end());
    if (poses_.empty() && rejected_ > 0)
      Fail("{}: topic {} holds no rigid pose ({} with a zero, NaN or non-unit quaternion or a non-finite position)",
           o_.path, o_.pose_topic, rejected_);
    if (poses_.empty()) Fail("{}: topic {} holds no message", o_.path, o_.pose_topic);
    if (rejected_ > 0)
      spdlog::warn("{}: {} poses of {} are not rigid (zero, NaN or non-unit quaternion) and are skipped", o_.path, rejected_,
                   o_.pose_topic);
  }
  // Whether the two poses around `t` have a rejected one between them: the pose at t would then be
  // interpolated over a gap the odometry did not mean, so the frame counts as outside the poses.
  bool AcrossARejectedPose(double t) const {
    if (rejected_times_.empty()) return false;
    const auto after = std::lower_bound(poses_.begin(), poses_.end(), t,
                                        [](const StampedPose& p, double time) { return p.time < time; });
    if (after == poses_.end() || after->time == t || after == poses_.begin()) return false;
    const double before = std::prev(after)->time;
    const auto r = std::upper_bound(rejected_times_.begin(), rejected_times_.end(), before);
    return r != rejected_times_.end() && *r < after->time;
  }
  void Reject(const ::ros::Time& stamp) {
    rejected_times_.push_back(stamp.toSec());
    ++rejected_;
  }

  void Add(const ::ros::Time& stamp, const std::string& child, const Transform& T) {
    poses_.push_back({stamp.toSec(), T});
    if (child_frame_.empty()) child_frame_ = child;
  }

  void ReadTf(const rosbag::Bag& bag, const TopicTypes& topics) {
    std::vector<std::string> tf_topics;
    for (const char* topic : {"/tf", "/tf_static"})
      if (topics.count(topic)) {
        RequireTopic(topics, o_.path, topic, {kTf});
        tf_topics.push_back(topic);
      }
    if (tf_topics.empty()) Fail("{}: no topic /tf or /tf_static for --tf-frames (the bag has: {})", o_.path, Listing(topics));
    rosbag::View view(bag, rosbag::TopicQuery(tf_topics));
    const double span = (view.getEndTime() - view.getBeginTime()).toSec();
    tf_ = std::make_unique<tf2::BufferCore>(::ros::Duration(span + 60.0));
    for (const rosbag::MessageInstance& m : view) {
      const auto msg = m.instantiate<tf2_msgs::TFMessage>();
      if (!msg) continue;
      const bool is_static = m.getTopic() == "/tf_static";
      for (const auto& t : msg->transforms) tf_->setTransform(t, "bag", is_static);
    }
    child_frame_ = o_.tf_child;
  }

  const BagOptions& o_;
  std::vector<StampedPose> poses_;
  std::unique_ptr<tf2::BufferCore> tf_;
  std::string child_frame_;
  std::size_t rejected_ = 0;
  std::vector<double> rejected_times_;  // sorted
};

// Reads the selected pairs in order in one pass over the image topics, decoding only those.
class PairReader {
 public:
  PairReader(const BagOptions& o, std::vector<std::pair<uint64_t, uint64_t>> pairs, cv::Size size)
      : o_(o), pairs_(std::move(pairs)), size_(size), bag_(OpenBag(o.path)) {
    for (const auto& [l, r] : pairs_) wanted_left_.insert(l), wanted_right_.insert(r);
    view_ = std::make_unique<rosbag::View>(*bag_, rosbag::TopicQuery(std::vector<std::string>{o.left_topic, o.right_topic}));
    it_ = view_->begin();
  }

  void Read(std::size_t i, cv::Mat& left, cv::Mat& right) {
    const auto [l, r] = pairs_[i];
    try {
      while (!(cache_left_.count(l) && cache_right_.count(r))) {
        if (it_ == view_->end()) Fail("{}: the images at {} s ended early", o_.path, l * 1e-9);
        const rosbag::MessageInstance& m = *it_;
        std_msgs::Header header;
        if (ImageHeader(m, header)) {
          const bool is_left = m.getTopic() == o_.left_topic;
          const uint64_t stamp = header.stamp.toNSec();
          if ((is_left ? wanted_left_ : wanted_right_).count(stamp))
            (is_left ? cache_left_ : cache_right_)[stamp] = DecodeImage(m, o_.path + ": " + m.getTopic());
        }
        ++it_;
      }
    } catch (const rosbag::BagException& e) {
      Fail("{}: cannot read the images ({})", o_.path, e.what());
    }
    left = Take(cache_left_, l, o_.left_topic);
    right = Take(cache_right_, r, o_.right_topic);
  }

 private:
  cv::Mat Take(std::map<uint64_t, cv::Mat>& cache, uint64_t stamp, const std::string& topic) {
    cv::Mat image = cache[stamp];
    cache.erase(stamp);
    if (image.size() != size_)
      Fail("{}: {} at {} s is {}x{}, the camera {}x{}", o_.path, topic, stamp * 1e-9, image.cols, image.rows, size_.width,
           size_.height);
    return image;
  }

  BagOptions o_;
  std::vector<std::pair<uint64_t, uint64_t>> pairs_;
  cv::Size size_;
  std::unique_ptr<rosbag::Bag> bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::set<uint64_t> wanted_left_, wanted_right_;
  std::map<uint64_t, cv::Mat> cache_left_, cache_right_;
};

// Poses of a body frame (not the images' frame) compose with the rig's T_cam0_imu: the transform
// from cam0 to that frame, or none when the poses are the left camera's.
std::optional<Transform> T_body_cam0(const PoseLookup& poses, const ImageIndex& index, const StereoCalibration& rig,
                                     const std::string& path) {
  const bool body_poses = !poses.child_frame().empty() && poses.child_frame() != index.left_frame;
  if (body_poses && rig.T_cam0_imu) return rig.T_cam0_imu->inverse();
  if (body_poses)
    spdlog::warn("{}: poses are of frame '{}', the images of '{}'; without a T_cam_imu (--calib) they are taken as the "
                 "left camera's",
                 path, poses.child_frame(), index.left_frame);
  return std::nullopt;
}

// Every frame_step-th pair with a pose, at most max_frames: their stamps, and the poses and times
// in `sequence`. Returns how many pairs lay outside the poses.
std::size_t SelectPairs(const std::vector<std::pair<uint64_t, uint64_t>>& pairs, const PoseLookup& poses,
                        const std::optional<Transform>& T_body_cam0, const RunOptions& options,
                        std::vector<std::pair<uint64_t, uint64_t>>& selected, StereoSequence& sequence) {
  std::size_t outside = 0;
  for (std::size_t i = 0; i < pairs.size(); i += options.frame_step) {
    if (options.max_frames > 0 && static_cast<int>(selected.size()) >= options.max_frames) break;
    const std::optional<Transform> T = poses.At(pairs[i].first);
    if (!T) {
      ++outside;
      continue;
    }
    selected.push_back(pairs[i]);
    sequence.T_world_cam0.push_back(T_body_cam0 ? *T * *T_body_cam0 : *T);
    sequence.times.push_back(pairs[i].first * 1e-9);
  }
  return outside;
}

nlohmann::json BagReport(const RunOptions& options, const TopicTypes& topics, const PoseLookup& poses,
                         const ImageIndex& index, std::size_t pairs, std::size_t outside, std::size_t mapped) {
  nlohmann::json topic_types = nlohmann::json::object();
  for (const auto& [topic, type] : topics) topic_types[topic] = type;
  const BagOptions& o = options.bag;
  return {{"path", o.path},
          {"topics", topic_types},
          {"left_topic", o.left_topic},
          {"right_topic", o.right_topic},
          {"pose_source", poses.source()},
          {"camera", options.calib.empty() ? "camera_info" : options.calib},
          {"left_images", index.left.size()},
          {"right_images", index.right.size()},
          {"pairs", pairs},
          {"unpaired_left", index.left.size() - pairs},
          {"frames_outside_poses", outside},
          {"poses_rejected", poses.rejected()},
          {"frames_mapped", mapped}};
}

// As for an EuRoC folder: the part of the truth the sequence saw, else all of it, beside the bag.
std::string GroundTruthBeside(const BagOptions& o) {
  if (!o.ground_truth_mesh.empty()) return o.ground_truth_mesh;
  for (const char* name : {"ground_truth_mesh_visible.ply", "ground_truth_mesh.ply"}) {
    const fs::path beside = fs::path(o.path).parent_path() / name;
    if (fs::is_regular_file(beside)) return beside.string();
  }
  return "";
}

// The depth images (and confidence images) of a bag: stamps, the depth's frame and size.
struct DepthIndex {
  std::vector<uint64_t> depth, confidence;  // header stamps, ns, sorted, each once
  std::string frame;                        // frame_id of the depth images
  std::size_t depth_repeated = 0, confidence_repeated = 0;  // images whose stamp an earlier one has
};

DepthIndex IndexDepth(const rosbag::Bag& bag, const BagOptions& o) {
  DepthIndex index;
  std::vector<std::string> topics{o.depth_topic};
  if (!o.confidence_topic.empty()) topics.push_back(o.confidence_topic);
  rosbag::View view(bag, rosbag::TopicQuery(topics));
  for (const rosbag::MessageInstance& m : view) {
    const auto image = m.instantiate<sensor_msgs::Image>();
    if (!image) continue;
    const bool depth = m.getTopic() == o.depth_topic;
    (depth ? index.depth : index.confidence).push_back(image->header.stamp.toNSec());
    if (depth && index.frame.empty()) index.frame = image->header.frame_id;
  }
  // A stamp is one frame: a repeated one (a driver that publishes twice, a bag merged from two
  // recordings) is mapped once, from its first image, and counted.
  for (auto [stamps, repeated] : {std::pair{&index.depth, &index.depth_repeated},
                                  std::pair{&index.confidence, &index.confidence_repeated}}) {
    std::sort(stamps->begin(), stamps->end());
    const std::size_t all = stamps->size();
    stamps->erase(std::unique(stamps->begin(), stamps->end()), stamps->end());
    *repeated = all - stamps->size();
  }
  return index;
}

// A depth frame's stamp and, where there is one, its confidence image's.
using DepthFrameStamps = std::pair<uint64_t, std::optional<uint64_t>>;

struct DepthSelection {
  std::size_t outside = 0;             // depth images outside the poses
  std::size_t without_confidence = 0;  // … with no confidence image of their stamp
};

// The nearest stamp within max_dt of `stamp`, if any.
std::optional<uint64_t> NearestStamp(const std::vector<uint64_t>& sorted, uint64_t stamp, double max_dt) {
  const auto max_ns = static_cast<int64_t>(std::llround(max_dt * 1e9));
  std::optional<uint64_t> best;
  const auto it = std::lower_bound(sorted.begin(), sorted.end(), stamp);
  for (auto c : {it, it == sorted.begin() ? it : std::prev(it)}) {
    if (c == sorted.end()) continue;
    const int64_t d = std::llabs(static_cast<int64_t>(*c) - static_cast<int64_t>(stamp));
    if (d <= max_ns && (!best || d < std::llabs(static_cast<int64_t>(*best) - static_cast<int64_t>(stamp)))) best = *c;
  }
  return best;
}

PinholeCamera DepthCameraOf(const rosbag::Bag& bag, const TopicTypes& topics, const BagOptions& o) {
  const std::string info_topic = CameraInfoTopic(o.depth_topic);
  if (!topics.count(info_topic))
    Fail("{}: no topic {} for the depth camera (the bag has: {})", o.path, info_topic, Listing(topics));
  RequireTopic(topics, o.path, info_topic, {kCameraInfo});
  rosbag::View view(bag, rosbag::TopicQuery(info_topic));
  for (const rosbag::MessageInstance& m : view)
    if (const auto info = m.instantiate<sensor_msgs::CameraInfo>()) return CameraFromCameraInfo(*info, o.path + ": " + info_topic);
  Fail("{}: {} holds no message", o.path, info_topic);
}

// T_pose_depth: from the poses' frame to the depth images' frame, when the poses are of another
// frame (a pose topic of the body or the left camera, depth from a camera of its own): the bag's
// TF between the two, else (with a warning) none.
std::optional<Transform> T_pose_depth(const rosbag::Bag& bag, const TopicTypes& topics, const PoseLookup& poses,
                                      const std::string& depth_frame, const std::string& path) {
  const std::string& pose_frame = poses.child_frame();
  if (pose_frame.empty() || depth_frame.empty() || pose_frame == depth_frame) return std::nullopt;
  std::vector<std::string> tf_topics;
  for (const char* topic : {"/tf_static", "/tf"})
    if (topics.count(topic) && topics.at(topic) == kTf) tf_topics.push_back(topic);
  if (!tf_topics.empty()) {
    tf2::BufferCore buffer(::ros::Duration(1e6));
    rosbag::View view(bag, rosbag::TopicQuery(tf_topics));
    for (const rosbag::MessageInstance& m : view)
      if (const auto msg = m.instantiate<tf2_msgs::TFMessage>())
        for (const auto& t : msg->transforms) buffer.setTransform(t, "bag", m.getTopic() == "/tf_static");
    try {
      return FromTransform(buffer.lookupTransform(pose_frame, depth_frame, ::ros::Time(0)).transform);
    } catch (const tf2::TransformException&) {
    }
  }
  spdlog::warn("{}: poses are of frame '{}', the depth images of '{}', and the bag's TF does not join them; the poses "
               "are taken as the depth camera's",
               path, pose_frame, depth_frame);
  return std::nullopt;
}

// Reads the selected depth frames in order in one pass over the depth and confidence topics.
class DepthReader {
 public:
  DepthReader(const BagOptions& o, std::vector<DepthFrameStamps> frames, const PinholeCamera& camera)
      : o_(o), frames_(std::move(frames)), camera_(camera), bag_(OpenBag(o.path)) {
    std::vector<std::string> topics{o.depth_topic};
    if (!o.confidence_topic.empty()) topics.push_back(o.confidence_topic);
    for (const auto& [d, c] : frames_) {
      wanted_depth_.insert(d);
      if (c) wanted_confidence_.insert(*c);
    }
    view_ = std::make_unique<rosbag::View>(*bag_, rosbag::TopicQuery(topics));
    it_ = view_->begin();
  }

  DepthFrame Read(std::size_t i) {
    const auto [d, c] = frames_[i];
    try {
      while (!(depth_.count(d) && (!c || confidence_.count(*c)))) {
        if (it_ == view_->end()) Fail("{}: the depth images at {} s ended early", o_.path, d * 1e-9);
        const rosbag::MessageInstance& m = *it_;
        if (const auto image = m.instantiate<sensor_msgs::Image>()) {
          const uint64_t stamp = image->header.stamp.toNSec();
          const std::string what = fmt::format("{}: {} at {:.6f} s", o_.path, m.getTopic(), stamp * 1e-9);
          // wanted_* lose a stamp once its image is read: a repeat of it is not read again.
          if (m.getTopic() == o_.depth_topic && wanted_depth_.erase(stamp))
            depth_[stamp] = Checked(DepthFromImage(*image, what, counts_), what);
          else if (m.getTopic() == o_.confidence_topic && wanted_confidence_.erase(stamp))
            confidence_[stamp] = Checked(ConfidenceFromImage(*image, o_.confidence_convention, what, counts_), what);
        }
        ++it_;
      }
    } catch (const rosbag::BagException& e) {
      Fail("{}: cannot read the depth images ({})", o_.path, e.what());
    }
    DepthFrame frame;
    frame.depth = Take(depth_, d);
    frame.confidence = c ? Take(confidence_, *c) : DepthConsistencyConfidence(frame.depth);
    return frame;
  }

  nlohmann::json Counts() const {
    return {{"invalid_depth_pixels", counts_.invalid_depth_pixels},
            {"out_of_range_confidence_pixels", counts_.out_of_range_confidence},
            {"invalid_confidence_pixels", counts_.invalid_confidence_pixels}};
  }

 private:
  cv::Mat Checked(cv::Mat image, const std::string& what) const {
    if (image.cols != camera_.width || image.rows != camera_.height)
      Fail("{} is {}x{}, the camera_info {}x{}", what, image.cols, image.rows, camera_.width, camera_.height);
    return image;
  }
  static cv::Mat Take(std::map<uint64_t, cv::Mat>& cache, uint64_t stamp) {
    cv::Mat image = cache[stamp];
    cache.erase(stamp);
    return image;
  }

  BagOptions o_;
  std::vector<DepthFrameStamps> frames_;
  PinholeCamera camera_;
  std::unique_ptr<rosbag::Bag> bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::set<uint64_t> wanted_depth_, wanted_confidence_;
  std::map<uint64_t, cv::Mat> depth_, confidence_;
  DepthInputCounts counts_;
};

// Every frame_step-th depth image with a pose (and, with a confidence topic, a confidence image
// of its stamp), at most max_frames: their stamps in `selected`, poses and times in `sequence`.
DepthSelection SelectDepthFrames(const DepthIndex& index, const PoseLookup& poses, const std::optional<Transform>& T_depth,
                                 const RunOptions& options, std::vector<DepthFrameStamps>& selected,
                                 DepthSequence& sequence) {
  const BagOptions& o = options.bag;
  DepthSelection counts;
  for (std::size_t i = 0; i < index.depth.size(); i += options.frame_step) {
    if (options.max_frames > 0 && static_cast<int>(selected.size()) >= options.max_frames) break;
    const uint64_t stamp = index.depth[i];
    const std::optional<Transform> T = poses.At(stamp);
    if (!T) {
      ++counts.outside;
      continue;
    }
    std::optional<uint64_t> confidence;
    if (!o.confidence_topic.empty()) {
      confidence = NearestStamp(index.confidence, stamp, o.max_pair_dt);
      if (!confidence) {
        ++counts.without_confidence;
        continue;
      }
    }
    selected.emplace_back(stamp, confidence);
    sequence.T_world_cam.push_back(T_depth ? *T * *T_depth : *T);
    sequence.times.push_back(stamp * 1e-9);
  }
  return counts;
}

nlohmann::json DepthBagReport(const BagOptions& o, const TopicTypes& topics, const PoseLookup& poses,
                              const DepthIndex& index, const DepthSelection& counts, std::size_t mapped) {
  nlohmann::json topic_types = nlohmann::json::object();
  for (const auto& [topic, type] : topics) topic_types[topic] = type;
  return {{"path", o.path},
          {"topics", topic_types},
          {"depth_topic", o.depth_topic},
          {"confidence_topic", o.confidence_topic.empty() ? "none: depth consistency stand-in" : o.confidence_topic},
          {"confidence_convention", EnumToString(o.confidence_convention)},
          {"depth_frame", index.frame},
          {"pose_source", poses.source()},
          {"camera", CameraInfoTopic(o.depth_topic)},
          {"depth_images", index.depth.size()},
          {"depth_images_repeated", index.depth_repeated},
          {"confidence_images_repeated", index.confidence_repeated},
          {"confidence_images", index.confidence.size()},
          {"frames_outside_poses", counts.outside},
          {"frames_without_confidence", counts.without_confidence},
          {"poses_rejected", poses.rejected()},
          {"frames_mapped", mapped}};
}

}  // namespace

DepthSequence ReadBagDepthSequence(const RunOptions& options, nlohmann::json& report) {
  const BagOptions& o = options.bag;
  if (!o.left_topic.empty() || !o.right_topic.empty())
    Fail("{}: give --depth-topic or --left-topic/--right-topic, not both", o.path);
  if (!o.confidence_topic.empty() && o.confidence_topic == o.depth_topic)
    Fail("{}: --depth-topic and --confidence-topic are both {}", o.path, o.depth_topic);
  options.Validate();
  DepthSequence sequence;
  std::vector<DepthFrameStamps> selected;
  try {
    const std::unique_ptr<rosbag::Bag> bag = OpenBag(o.path);
    const TopicTypes topics = Topics(*bag);
    RequireTopic(topics, o.path, o.depth_topic, {kImage});
    if (!o.confidence_topic.empty()) RequireTopic(topics, o.path, o.confidence_topic, {kImage});
    sequence.camera = DepthCameraOf(*bag, topics, o);
    const DepthIndex index = IndexDepth(*bag, o);
    if (index.depth.empty()) Fail("{}: topic {} holds no image", o.path, o.depth_topic);
    BagOptions pose_options = o;
    if (!o.tf_parent.empty()) pose_options.tf_child = index.frame;  // TF: the depth's own frame
    const PoseLookup poses(*bag, topics, pose_options);
    const std::optional<Transform> T_depth = T_pose_depth(*bag, topics, poses, index.frame, o.path);
    const DepthSelection counts = SelectDepthFrames(index, poses, T_depth, options, selected, sequence);
    report["bag"] = DepthBagReport(o, topics, poses, index, counts, selected.size());
    if (selected.empty())
      Fail("{}: none of the {} depth images of {} has a pose{}", o.path, index.depth.size(), o.depth_topic,
           o.confidence_topic.empty() ? "" : " and a confidence image");
    if (counts.outside > 0)
      spdlog::warn("{}: {} depth images lie outside the poses of {} and are skipped", o.path, counts.outside, poses.source());
    if (index.depth_repeated + index.confidence_repeated > 0)
      spdlog::warn("{}: {} depth and {} confidence images repeat the stamp of an earlier one; each stamp is mapped once, "
                   "from its first image", o.path, index.depth_repeated, index.confidence_repeated);
    if (counts.without_confidence > 0)
      spdlog::warn("{}: {} depth images have no image on {} within {} s and are skipped", o.path, counts.without_confidence,
                   o.confidence_topic, o.max_pair_dt);
    if (o.confidence_topic.empty())
      spdlog::info("{}: no --confidence-topic: each depth pixel's confidence is its agreement with its 3x3 neighbours "
                   "(docs/depth_input.md)", o.path);
  } catch (const rosbag::BagException& e) {
    Fail("{}: cannot read the bag ({})", o.path, e.what());
  }
  auto reader = std::make_shared<DepthReader>(o, selected, sequence.camera);
  sequence.read = [reader](std::size_t i) { return reader->Read(i); };
  sequence.input_counts = [reader] { return nlohmann::json(reader->Counts()); };
  sequence.ground_truth_mesh = GroundTruthBeside(o);
  return sequence;
}

StereoSequence ReadBagSequence(const RunOptions& options, nlohmann::json& report) {
  const BagOptions& o = options.bag;
  if (o.left_topic.empty() || o.right_topic.empty()) Fail("{}: --left-topic and --right-topic are required", o.path);
  if (o.left_topic == o.right_topic)
    Fail("{}: --left-topic and --right-topic are both {}; give the left and the right camera's topics", o.path, o.left_topic);
  if (!(o.max_pair_dt >= 0)) Fail("bag.max_pair_dt: must be 0 or more seconds, got {}", o.max_pair_dt);
  options.Validate();
  StereoSequence sequence;
  std::vector<std::pair<uint64_t, uint64_t>> selected;
  try {
    const std::unique_ptr<rosbag::Bag> bag = OpenBag(o.path);
    const TopicTypes topics = Topics(*bag);
    RequireTopic(topics, o.path, o.left_topic, {kImage, kCompressed});
    RequireTopic(topics, o.path, o.right_topic, {kImage, kCompressed});
    sequence.calibration = BagCalibration(*bag, topics, options);
    const PoseLookup poses(*bag, topics, o);
    const ImageIndex index = IndexImages(*bag, o);
    sequence.size = sequence.calibration.cam0.size.empty() ? index.size : sequence.calibration.cam0.size;
    const std::vector<std::pair<uint64_t, uint64_t>> pairs = PairStamps(index, o.max_pair_dt);
    const std::size_t outside =
        SelectPairs(pairs, poses, T_body_cam0(poses, index, sequence.calibration, o.path), options, selected, sequence);
    report["bag"] = BagReport(options, topics, poses, index, pairs.size(), outside, selected.size());
    if (selected.empty()) {
      if (pairs.empty())
        Fail("{}: no left image of {} has a right image of {} within {} s", o.path, o.left_topic, o.right_topic, o.max_pair_dt);
      Fail("{}: none of the {} image pairs lies within the poses of {}", o.path, pairs.size(), poses.source());
    }
    if (outside > 0) spdlog::warn("{}: {} image pairs lie outside the poses of {} and are skipped", o.path, outside, poses.source());
  } catch (const rosbag::BagException& e) {
    Fail("{}: cannot read the bag ({})", o.path, e.what());
  }
  auto reader = std::make_shared<PairReader>(o, selected, sequence.size);
  sequence.read = [reader](std::size_t i, cv::Mat& left, cv::Mat& right) { reader->Read(i, left, right); };
  sequence.ground_truth_mesh = GroundTruthBeside(o);
  return sequence;
}

nlohmann::json RunBag(const RunOptions& options, const std::string& out_dir) {
  options.ValidateInput();
  options.CheckOutputApart(out_dir);
  nlohmann::json report = nlohmann::json::object();
  if (!options.bag.depth_topic.empty()) {
    const DepthSequence sequence = ReadBagDepthSequence(options, report);  // fills the report first
    return MapSequence(sequence, options, out_dir, report);
  }
  const StereoSequence sequence = ReadBagSequence(options, report);
  return MapSequence(sequence, options, out_dir, report);
}

namespace {

// Frame k's depth sensor messages (and, with the first frame, the depth camera's place on the rig).
void WriteDepthSensor(rosbag::Bag& bag, const sim::Simulation& sim, std::size_t k, const sim::StereoFrame& frame,
                      std_msgs::Header header) {
  using T = SimulatedBagTopics;
  const sim::DepthSensorOptions& o = sim.depth_sensor;
  const sim::SensorDepth sensed = sim.SenseDepth(k, frame);
  header.frame_id = o.Registered() ? T::kLeftFrame : T::kDepthFrame;
  if (k == 0 && !o.Registered()) {
    tf2_msgs::TFMessage rig;
    geometry_msgs::TransformStamped t;
    t.header = header;
    t.header.frame_id = T::kLeftFrame;
    t.child_frame_id = T::kDepthFrame;
    t.transform = ToTransform(sim.T_left_depth());
    rig.transforms.push_back(t);
    bag.write("/tf_static", header.stamp, rig);
  }
  cv::Mat depth = sensed.depth;
  std::string encoding = "32FC1";
  if (o.encoding == sim::DepthEncoding::k16UC1) {
    depth = cv::Mat(sensed.depth.size(), CV_16U);
    for (int i = 0; i < depth.rows * depth.cols; ++i) {
      const double mm = std::round(1e3 * sensed.depth.at<float>(i));
      depth.at<uint16_t>(i) = mm > 0 && mm <= 65535 ? static_cast<uint16_t>(mm) : 0;  // 0 = none, as beyond 65.5 m
    }
    encoding = "16UC1";
  }
  bag.write(T::kDepthImage, header.stamp, *cv_bridge::CvImage(header, encoding, depth).toImageMsg());
  sensor_msgs::CameraInfo info = RectifiedCameraInfo(sim.rig.camera, 0.0, false, header.frame_id);
  info.header = header;
  bag.write(T::kDepthInfo, header.stamp, info);
  cv::Mat confidence = sensed.confidence;
  if (o.confidence_convention == ConfidenceConvention::kZed) confidence = 100.0f * (1.0f - sensed.confidence);
  bag.write(T::kConfidence, header.stamp, *cv_bridge::CvImage(header, "32FC1", confidence).toImageMsg());
}

}  // namespace

sim::DatasetPaths WriteSimulationBag(const sim::Simulation& sim, const sim::SimulatorOptions& options,
                                     const std::string& out_dir, const sim::Progress& progress) {
  using T = SimulatedBagTopics;
  sim::GroundTruthWriter truth(sim, options, out_dir);
  const std::string path = out_dir + "/sequence.bag", partial = path + ".partial";
  try {
    rosbag::Bag bag(partial, rosbag::bagmode::Write);
    for (std::size_t k = 0; k < sim.poses.size(); ++k) {
      const sim::StereoFrame frame = sim.Render(k);
      ::ros::Time stamp;
      stamp.fromNSec(static_cast<uint64_t>(sim.poses[k].stamp_ns));
      std_msgs::Header header;
      header.stamp = stamp;
      header.seq = static_cast<uint32_t>(k);
      for (const bool right : {false, true}) {
        header.frame_id = right ? T::kRightFrame : T::kLeftFrame;
        const sensor_msgs::ImagePtr image = cv_bridge::CvImage(header, "mono8", right ? frame.right : frame.left).toImageMsg();
        bag.write(right ? T::kRightImage : T::kLeftImage, stamp, *image);
        sensor_msgs::CameraInfo info = RectifiedCameraInfo(sim.rig.camera, sim.rig.baseline, right, header.frame_id);
        info.header = header;
        bag.write(right ? T::kRightInfo : T::kLeftInfo, stamp, info);
      }
      if (sim.depth_sensor.enabled) WriteDepthSensor(bag, sim, k, frame, header);
      nav_msgs::Odometry odom;
      odom.header = header;
      odom.header.frame_id = T::kWorldFrame;
      odom.child_frame_id = T::kLeftFrame;
      odom.pose.pose = ToPose(sim.poses[k].T_world_cam);
      bag.write(T::kOdometry, stamp, odom);
      tf2_msgs::TFMessage tf;
      geometry_msgs::TransformStamped t;
      t.header = odom.header;
      t.child_frame_id = T::kLeftFrame;
      t.transform = ToTransform(sim.poses[k].T_world_cam);
      tf.transforms.push_back(t);
      bag.write("/tf", stamp, tf);
      truth.Add(k, frame.depth);
      if (progress) progress(k + 1, sim.poses.size());
    }
    bag.close();
  } catch (const rosbag::BagException& e) {
    std::error_code ignored;
    fs::remove(partial, ignored);
    Fail("{}: cannot write the bag ({})", path, e.what());
  }
  sim::DatasetPaths paths = truth.Finish(options);
  fs::rename(partial, path);
  paths.root = path;
  return paths;
}

}  // namespace confmap::ros1
