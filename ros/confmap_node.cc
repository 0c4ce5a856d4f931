// confmap_node: live mapping for RViz, a thin shell over the Mapper.
//   subscribes  ~input stereo (default): left/image_raw, right/image_raw, left/camera_info,
//               right/camera_info (relative: remap them);
//               ~input depth: depth/image (32FC1 metres or 16UC1 millimetres), depth/camera_info and,
//               when something publishes it, confidence/image (32FC1 in ~confidence_convention:
//               unit [0, 1] or zed 0–100, lower = more confident), paired by stamp; without it each
//               pixel's agreement with its neighbours stands in (said once in the log);
//               poses from TF (~world_frame → the image's frame_id) or `odom` (composed with TF from
//               odom's child frame to the image's when they differ)
//   publishes   ~mesh (Marker TRIANGLE_LIST, VIBGYOR by confidence), ~surface_voxels and
//               ~esdf_slice (PointCloud2), ~depth and ~confidence (32FC1, per frame)
//   services    ~generate_mesh (writes ~output_dir/mesh.ply), ~save_map (~output_dir/map.cmap), ~clear_map,
//               ~plan_next_view (nav_msgs/GetPlan: the next view from request.start, or from the last
//               fused camera when its frame_id is empty, as the plan's last pose, and the path there;
//               needs the ESDF), publishing ~next_view, ~view_path and ~view_candidates (arrows
//               coloured by utility)
//   parameters  ~preset (realtime | quality | paper, applied first), ~config (a YAML file of the
//               Mapper's keys, as `confmap defaults run` prints under `mapper:`), ~mapper/... (the
//               same keys, overriding it), ~world_frame (world), ~input (stereo | depth),
//               ~confidence_convention (unit | zed), ~pose_source (tf | odom), ~publish_period (1 s),
//               ~output_dir (.), ~planner/... (the `planner` keys of `confmap explore`'s config.yaml)
// It keeps up by fusing the newest frame and dropping older ones (a queue of one), and counts them;
// frames it cannot use (bad encodings, sizes that disagree with camera_info) are counted and
// warned about, throttled.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include <boost/bind/bind.hpp>
#include <cv_bridge/cv_bridge.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/GetPlan.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>
#include <yaml-cpp/yaml.h>

#include "confmap/core/colormap.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_query.h"
#include "confmap/io/euroc.h"
#include "confmap/io/ply.h"
#include "confmap/pipeline/depth_input.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"
#include "confmap/plan/inspection.h"
#include "confmap/plan/view_planner.h"
#include "ros/messages.h"

namespace confmap::ros1 {
namespace {

// The parameter server's values as YAML, so the options loader (and its errors) are the CLI's.
YAML::Node ToYaml(XmlRpc::XmlRpcValue& value) {
  switch (value.getType()) {
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node node(YAML::NodeType::Map);
      for (auto& [key, child] : value) node[key] = ToYaml(child);
      return node;
    }
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node node(YAML::NodeType::Sequence);
      for (int i = 0; i < value.size(); ++i) node.push_back(ToYaml(value[i]));
      return node;
    }
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(value) ? "true" : "false");
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(std::to_string(static_cast<int>(value)));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(fmt::format("{}", static_cast<double>(value)));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(value));
    default:
      return YAML::Node();
  }
}

// The preset (~preset, else the config file's `preset`, else realtime), then the file, then ~mapper/...
MapperOptions LoadMapperOptions(::ros::NodeHandle& pnh) {
  MapperOptions options;
  options.mesh.color = MeshColor::kConfidence;
  std::string preset_name;
  std::optional<Preset> forced;
  if (pnh.getParam("preset", preset_name)) forced = EnumFromString<Preset>(preset_name, pnh.resolveName("preset"));
  std::string config;
  YAML::Node root;
  if (pnh.getParam("config", config) && !config.empty()) {
    const YAML::Node file = LoadConfigYaml(config);
    // A run's config.yaml gives its `mapper` section, under the preset at its top.
    if (file.IsMap() && file["mapper"]) {
      root = YAML::Clone(file["mapper"]);
      if (file["preset"]) root["preset"] = YAML::Clone(file["preset"]);
    } else {
      root = file;
    }
  }
  const Preset preset = LoadWithPreset(root, config, forced, options, options);
  XmlRpc::XmlRpcValue mapper;
  if (pnh.getParam("mapper", mapper)) {
    OptionsReader reader(ToYaml(mapper), pnh.resolveName("mapper"));
    VisitFields(reader, options);
    reader.Finish();
  }
  CheckPresetInputs(preset, options.stereo, pnh.resolveName("mapper/stereo/raft/weights"));
  return options;
}

// The Mapper's map as the planner reads it.
InspectedMap InspectedMapOf(const Mapper& mapper) {
  return {mapper.tsdf(), mapper.esdf(), mapper.camera(), mapper.origin().vector()};
}

// ~planner/...: the view planner's options (plan/view_planner.h), as `confmap explore` reads them.
ViewPlannerOptions LoadPlannerOptions(::ros::NodeHandle& pnh) {
  ViewPlannerOptions options;
  XmlRpc::XmlRpcValue planner;
  if (pnh.getParam("planner", planner)) {
    OptionsReader reader(ToYaml(planner), pnh.resolveName("planner"));
    VisitFields(reader, options);
    reader.Finish();
  }
  options.Validate(pnh.resolveName("planner"));
  return options;
}

// The candidates as arrows along their view directions, coloured on the VIBGYOR scale by utility
// from the worst (violet) to the best (red); the previous arrows are deleted first.
visualization_msgs::MarkerArray CandidateMarkers(const ViewDecision& decision, const Eigen::Vector3d& origin,
                                                 const std::string& frame, const ::ros::Time& stamp) {
  visualization_msgs::MarkerArray out;
  visualization_msgs::Marker clear;
  clear.header.frame_id = frame;
  clear.action = visualization_msgs::Marker::DELETEALL;
  out.markers.push_back(clear);
  if (decision.candidates.empty()) return out;
  const float best = decision.candidates.front().utility, worst = decision.candidates.back().utility;
  for (std::size_t i = 0; i < decision.candidates.size(); ++i) {
    const ViewScore& c = decision.candidates[i];
    visualization_msgs::Marker m;
    m.header.frame_id = frame;
    m.header.stamp = stamp;
    m.ns = "view_candidates";
    m.id = static_cast<int>(i);
    m.type = visualization_msgs::Marker::ARROW;
    const Eigen::Vector3d p = c.T_world_cam.translation() + origin, tip = p + 0.4 * c.T_world_cam.linear().col(2);
    for (const Eigen::Vector3d& q : {p, tip}) {
      geometry_msgs::Point point;
      point.x = q.x(), point.y = q.y(), point.z = q.z();
      m.points.push_back(point);
    }
    m.pose.orientation.w = 1;
    m.scale.x = 0.03, m.scale.y = 0.06, m.scale.z = 0.08;
    const Rgb rgb = Vibgyor(best > worst ? (c.utility - worst) / (best - worst) : 1.0f, 0.0f, 1.0f);
    m.color.r = rgb[0] / 255.0f, m.color.g = rgb[1] / 255.0f, m.color.b = rgb[2] / 255.0f, m.color.a = 1.0f;
    out.markers.push_back(m);
  }
  return out;
}

using ImagePtr = sensor_msgs::ImageConstPtr;
using SyncPolicy = message_filters::sync_policies::ApproximateTime<sensor_msgs::Image, sensor_msgs::Image>;

class MappingNode {
 public:
  MappingNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
      : nh_(nh),
        options_(LoadMapperOptions(pnh)),
        planner_options_(LoadPlannerOptions(pnh)),
        inspection_(planner_options_),
        tf_listener_(tf_),
        sync_(SyncPolicy(5)) {
    pnh.param<std::string>("world_frame", world_frame_, "world");
    pnh.param<std::string>("pose_source", pose_source_, "tf");
    pnh.param<std::string>("output_dir", output_dir_, ".");
    std::string input = "stereo", convention = "unit";
    pnh.param<std::string>("input", input, "stereo");
    pnh.param<std::string>("confidence_convention", convention, "unit");
    confidence_convention_ = EnumFromString<ConfidenceConvention>(convention, pnh.resolveName("confidence_convention"));
    double period = 1.0;
    pnh.param("publish_period", period, 1.0);
    if (pose_source_ != "tf" && pose_source_ != "odom")
      Fail("{}: '{}' is not one of tf|odom", pnh.resolveName("pose_source"), pose_source_);
    if (input != "stereo" && input != "depth") Fail("{}: '{}' is not one of stereo|depth", pnh.resolveName("input"), input);
    if (!(period > 0)) Fail("{}: must be positive seconds, got {}", pnh.resolveName("publish_period"), period);
    depth_mode_ = input == "depth";
    if (depth_mode_) {
      info_subs_[0] = nh.subscribe("depth/camera_info", 1, &MappingNode::SetLeftInfo, this);
      depth_sub_ = nh.subscribe("depth/image", 4, &MappingNode::OfferDepth, this);
      confidence_sub_ = nh.subscribe("confidence/image", 8, &MappingNode::OfferConfidence, this);
    } else {
      left_sub_.subscribe(nh, "left/image_raw", 2);
      right_sub_.subscribe(nh, "right/image_raw", 2);
      sync_.connectInput(left_sub_, right_sub_);
      info_subs_[0] = nh.subscribe("left/camera_info", 1, &MappingNode::SetLeftInfo, this);
      info_subs_[1] = nh.subscribe("right/camera_info", 1, &MappingNode::SetRightInfo, this);
      sync_.registerCallback(boost::bind(&MappingNode::Offer, this, boost::placeholders::_1, boost::placeholders::_2));
    }
    if (pose_source_ == "odom") odom_sub_ = nh.subscribe("odom", 50, &MappingNode::AddOdometry, this);
    mesh_pub_ = pnh.advertise<visualization_msgs::Marker>("mesh", 1, true);
    voxels_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("surface_voxels", 1, true);
    esdf_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("esdf_slice", 1, true);
    depth_pub_ = pnh.advertise<sensor_msgs::Image>("depth", 1);
    confidence_pub_ = pnh.advertise<sensor_msgs::Image>("confidence", 1);
    generate_srv_ = pnh.advertiseService("generate_mesh", &MappingNode::GenerateMesh, this);
    clear_srv_ = pnh.advertiseService("clear_map", &MappingNode::ClearMap, this);
    save_srv_ = pnh.advertiseService("save_map", &MappingNode::SaveMap, this);
    plan_srv_ = pnh.advertiseService("plan_next_view", &MappingNode::PlanNextView, this);
    next_view_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("next_view", 1, true);
    view_path_pub_ = pnh.advertise<nav_msgs::Path>("view_path", 1, true);
    candidates_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("view_candidates", 1, true);
    publish_timer_ = nh.createWallTimer(::ros::WallDuration(period), &MappingNode::OnTimer, this);
    worker_ = std::thread([this] { Work(); });
    const std::string inputs = depth_mode_ ? depth_sub_.getTopic() + " (confidence " + confidence_sub_.getTopic() + ", " +
                                                 convention + ")"
                                           : left_sub_.getTopic() + " and " + right_sub_.getTopic();
    ROS_INFO("confmap_node: mapping %s into %s, poses from %s, publishing every %.2f s, ESDF %s", inputs.c_str(),
             world_frame_.c_str(), pose_source_.c_str(), period, options_.esdf.enabled ? "on" : "off");
  }

  ~MappingNode() {
    {
      std::lock_guard<std::mutex> lock(pending_mutex_);
      stop_ = true;
    }
    pending_cv_.notify_all();
    worker_.join();
    // rosconsole may already be shut down here: the closing figures go straight to stdout.
    std::printf("confmap_node: %zu frames fused, %zu dropped to keep up, %zu without a pose, %zu unusable; %.1f ms per "
                "fused frame\n",
                fused_.load(), dropped_.load(), no_pose_.load(), unusable_.load(), fused_ ? fuse_ms_ / fused_ : 0.0);
    std::fflush(stdout);
  }

 private:
  void SetLeftInfo(const sensor_msgs::CameraInfoConstPtr& info) { SetInfo(0, info); }
  void SetRightInfo(const sensor_msgs::CameraInfoConstPtr& info) { SetInfo(1, info); }
  void SetInfo(int side, const sensor_msgs::CameraInfoConstPtr& info) {
    std::lock_guard<std::mutex> lock(info_mutex_);
    info_[side] = info;
  }
  void OnTimer(const ::ros::WallTimerEvent&) { Publish(); }

  void AddOdometry(const nav_msgs::OdometryConstPtr& odom) {
    std::lock_guard<std::mutex> lock(odom_mutex_);
    if (!IsRigidPose(odom->pose.pose)) {
      ROS_WARN_THROTTLE(5.0, "confmap_node: odom pose at %.3f is not rigid (zero, NaN or non-unit quaternion); skipped",
                        odom->header.stamp.toSec());
      return;
    }
    odom_.push_back({odom->header.stamp.toSec(), FromPose(odom->pose.pose)});
    odom_child_ = odom->child_frame_id;
    if (odom_.size() > 400) odom_.pop_front();
  }

  // Depth mode: a depth image waits for the confidence image of its stamp. While confidence
  // images come (one in the last two seconds), up to four wait and older ones are dropped; while
  // none come, a depth image waits one frame and then goes with the stand-in.
  void OfferDepth(const ImagePtr& depth) {
    std::lock_guard<std::mutex> lock(pairing_mutex_);
    waiting_depth_.push_back(depth);
    PairDepth();
    const bool flowing = !last_confidence_.isZero() && (::ros::WallTime::now() - last_confidence_).toSec() < 2.0;
    while (waiting_depth_.size() > (flowing ? 4u : 1u)) {
      const ImagePtr oldest = waiting_depth_.front();
      waiting_depth_.pop_front();
      if (flowing) {
        ++dropped_;
        continue;
      }
      if (!stand_in_said_) {
        ROS_INFO("confmap_node: no confidence/image: each depth pixel's confidence is its agreement with its 3x3 "
                 "neighbours");
        stand_in_said_ = true;
      }
      Offer(oldest, nullptr);
    }
  }

  void OfferConfidence(const ImagePtr& confidence) {
    std::lock_guard<std::mutex> lock(pairing_mutex_);
    last_confidence_ = ::ros::WallTime::now();
    confidence_.push_back(confidence);
    if (confidence_.size() > 8) confidence_.pop_front();
    PairDepth();
  }

  // Offers every waiting depth image whose confidence has come (stamps within 1 ms).
  void PairDepth() {
    for (auto d = waiting_depth_.begin(); d != waiting_depth_.end();) {
      const auto c = std::find_if(confidence_.begin(), confidence_.end(), [&](const ImagePtr& image) {
        return std::abs((image->header.stamp - (*d)->header.stamp).toSec()) <= 1e-3;
      });
      if (c == confidence_.end()) {
        ++d;
        continue;
      }
      Offer(*d, *c);
      confidence_.erase(c);
      d = waiting_depth_.erase(d);
    }
  }

  // The newest pair replaces any pair still waiting: the map follows the present, not a backlog.
  void Offer(const ImagePtr& left, const ImagePtr& right) {
    {
      std::lock_guard<std::mutex> lock(pending_mutex_);
      if (pending_.first) ++dropped_;
      pending_ = {left, right};
    }
    pending_cv_.notify_one();
  }

  void Work() {
    while (true) {
      std::pair<ImagePtr, ImagePtr> pair;
      {
        std::unique_lock<std::mutex> lock(pending_mutex_);
        pending_cv_.wait(lock, [this] { return stop_ || pending_.first; });
        if (stop_) return;
        std::swap(pair, pending_);
      }
      try {
        if (depth_mode_) FuseDepth(*pair.first, pair.second.get());
        else Fuse(*pair.first, *pair.second);
      } catch (const std::exception& e) {
        ++unusable_;
        ROS_WARN_THROTTLE(5.0, "confmap_node: frame skipped (%zu so far): %s", unusable_.load(), e.what());
      }
    }
  }

  std::optional<Transform> PoseAt(const std_msgs::Header& header) {
    if (pose_source_ == "tf") {
      try {
        return FromTransform(tf_.lookupTransform(world_frame_, header.frame_id, header.stamp, ::ros::Duration(0.2)).transform);
      } catch (const tf2::TransformException& e) {
        ROS_WARN_THROTTLE(5.0, "confmap_node: no pose for %s at %.3f: %s", header.frame_id.c_str(), header.stamp.toSec(), e.what());
        return std::nullopt;
      }
    }
    const double t = header.stamp.toSec();
    // The odometry of an image's stamp often comes just after the image (as TF may): wait for it
    // up to 0.2 s, as the TF lookup does.
    for (int wait = 0; wait < 10; ++wait) {
      {
        std::lock_guard<std::mutex> lock(odom_mutex_);
        if (!odom_.empty() && odom_.back().time >= t - 1e-6) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::vector<StampedPose> poses;
    {
      std::lock_guard<std::mutex> lock(odom_mutex_);
      poses.assign(odom_.begin(), odom_.end());
    }
    if (poses.empty() || t < poses.front().time - 1e-6 || t > poses.back().time + 1e-6) return std::nullopt;
    const Transform T_world_child = InterpolatePose(poses, t, "odom", 1e-6);
    std::string child;
    {
      std::lock_guard<std::mutex> lock(odom_mutex_);
      child = odom_child_;
    }
    if (child.empty() || child == header.frame_id) return T_world_child;
    // Odometry of another frame (the body, the left camera): the rig's TF to the image's frame.
    try {
      return T_world_child * FromTransform(tf_.lookupTransform(child, header.frame_id, ::ros::Time(0)).transform);
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "confmap_node: odom is of %s, the image of %s, and TF does not join them (%s); taking the "
                        "odom pose as the image's", child.c_str(), header.frame_id.c_str(), e.what());
      return T_world_child;
    }
  }

  // Builds the Mapper from the first camera_info pair (StereoRig::From: rectified cameras directly,
  // raw ones behind a rectifier with the config's rectify options).
  bool EnsureMapper() {
    if (mapper_) return true;
    if (depth_mode_) return EnsureDepthMapper();
    sensor_msgs::CameraInfoConstPtr left, right;
    {
      std::lock_guard<std::mutex> lock(info_mutex_);
      left = info_[0], right = info_[1];
    }
    if (!left || !right) {
      ROS_WARN_THROTTLE(5.0, "confmap_node: waiting for left/camera_info and right/camera_info");
      return false;
    }
    const StereoCalibration c = CalibrationFromCameraInfo(*left, *right, "camera_info");
    const StereoRig rig = StereoRig::From(c, cv::Size(static_cast<int>(left->width), static_cast<int>(left->height)),
                                          options_.rectify);
    std::lock_guard<std::mutex> lock(map_mutex_);
    mapper_ = std::make_unique<Mapper>(options_, rig);
    ROS_INFO("confmap_node: %dx%d rig, baseline %.3f m, %s", rig.size().width, rig.size().height, rig.baseline(),
             rig.rectifies() ? "rectifying raw images" : "rectified images");
    return true;
  }

  // Depth mode: the Mapper of the first depth/camera_info's camera.
  bool EnsureDepthMapper() {
    sensor_msgs::CameraInfoConstPtr info;
    {
      std::lock_guard<std::mutex> lock(info_mutex_);
      info = info_[0];
    }
    if (!info) {
      ROS_WARN_THROTTLE(5.0, "confmap_node: waiting for depth/camera_info");
      return false;
    }
    const PinholeCamera camera = CameraFromCameraInfo(*info, "depth/camera_info");
    std::lock_guard<std::mutex> lock(map_mutex_);
    depth_camera_ = camera;
    mapper_ = std::make_unique<Mapper>(options_, camera);
    ROS_INFO("confmap_node: %dx%d depth camera, fx %.1f", depth_camera_->width, depth_camera_->height, depth_camera_->fx);
    return true;
  }

  void FuseDepth(const sensor_msgs::Image& depth_msg, const sensor_msgs::Image* confidence_msg) {
    if (!EnsureMapper()) return;
    DepthInputCounts counts;
    DepthFrame frame;
    frame.depth = DepthFromImage(depth_msg, "depth/image", counts);
    frame.confidence = confidence_msg
                           ? ConfidenceFromImage(*confidence_msg, confidence_convention_, "confidence/image", counts)
                           : DepthConsistencyConfidence(frame.depth);
    for (const auto& [image, topic] : {std::pair{&frame.depth, "depth/image"}, std::pair{&frame.confidence, "confidence/image"}})
      if (image->cols != depth_camera_->width || image->rows != depth_camera_->height)
        Fail("{} is {}x{}, depth/camera_info {}x{}", topic, image->cols, image->rows, depth_camera_->width,
             depth_camera_->height);
    if (counts.invalid_depth_pixels > 0)
      ROS_WARN_THROTTLE(5.0, "confmap_node: depth/image at %.3f has %lld NaN, infinite or negative pixels, taken as none",
                        depth_msg.header.stamp.toSec(), counts.invalid_depth_pixels);
    const std::optional<Transform> T_world_cam = PoseAt(depth_msg.header);
    if (!T_world_cam) {
      ++no_pose_;
      return;
    }
    Timer timer;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      mapper_->IntegrateDepth(frame, *T_world_cam);
      RecordView(*T_world_cam, frame.depth, frame.confidence);
      last_stamp_ = depth_msg.header.stamp.toSec();
      last_position_ = T_world_cam->translation();
    }
    Published(depth_msg.header, frame.depth, frame.confidence, 1e3 * timer.Seconds());
  }

  // What the view planner counts as looked through (under map_mutex_), in the map's frame as the
  // layers are, and what confidence the frame's depth got at its ranges and incidences; only where
  // the ESDF is on, as the planner needs it.
  void RecordView(const Transform& T_world_cam, const cv::Mat& depth, const cv::Mat& confidence) {
    if (!options_.esdf.enabled) return;
    inspection_.RecordView(InspectedMapOf(*mapper_), T_world_cam, depth, confidence);
  }

  // The frame's depth and confidence out, and the counts.
  void Published(const std_msgs::Header& header, const cv::Mat& depth, const cv::Mat& confidence, double ms) {
    fuse_ms_ = fuse_ms_ + ms;
    ++fused_;
    depth_pub_.publish(cv_bridge::CvImage(header, "32FC1", depth).toImageMsg());
    confidence_pub_.publish(cv_bridge::CvImage(header, "32FC1", confidence).toImageMsg());
    ROS_INFO_THROTTLE(5.0, "confmap_node: %zu frames fused (%.1f ms the last), %zu dropped to keep up, %zu without a pose",
                      fused_.load(), ms, dropped_.load(), no_pose_.load());
  }

  void Fuse(const sensor_msgs::Image& left_msg, const sensor_msgs::Image& right_msg) {
    if (!EnsureMapper()) return;
    const std::optional<Transform> T_world_cam0 = PoseAt(left_msg.header);
    if (!T_world_cam0) {
      ++no_pose_;
      return;
    }
    const cv::Mat left = ToGrey(left_msg, "left/image_raw"), right = ToGrey(right_msg, "right/image_raw");
    Timer timer;
    cv::Mat depth, confidence;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      mapper_->Integrate(left, right, *T_world_cam0);
      RecordView(*T_world_cam0, mapper_->last_stereo().depth, mapper_->last_stereo().confidence);
      last_stamp_ = left_msg.header.stamp.toSec();
      last_position_ = T_world_cam0->translation();
      depth = mapper_->last_stereo().depth.clone();
      confidence = mapper_->last_stereo().confidence.clone();
    }
    Published(left_msg.header, depth, confidence, 1e3 * timer.Seconds());
  }

  void Publish() {
    Mesh mesh;
    PointCloud voxels, esdf;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      if (!mapper_) return;
      mapper_->UpdateMesh();  // changed blocks only
      mesh = mapper_->mesh();
      voxels = mapper_->SurfaceVoxels();
      if (options_.esdf.enabled) {
        mapper_->UpdateEsdf();
        esdf = ExtractEsdfCloud(mapper_->esdf());
        esdf.origin = mapper_->origin().vector();
      }
    }
    const ::ros::Time now = ::ros::Time::now();
    visualization_msgs::Marker marker = MeshMarker(mesh, world_frame_, options_.mesh.confidence_min, options_.mesh.confidence_max);
    marker.header.stamp = now;
    mesh_pub_.publish(marker);
    sensor_msgs::PointCloud2 cloud = SurfaceVoxelCloud(voxels, world_frame_);
    cloud.header.stamp = now;
    voxels_pub_.publish(cloud);
    if (options_.esdf.enabled) {
      sensor_msgs::PointCloud2 slice = EsdfSliceCloud(esdf, options_.esdf.slice_height, options_.tsdf.voxel_size, world_frame_);
      slice.header.stamp = now;
      esdf_pub_.publish(slice);
    }
  }

  // A Trigger service that writes `name` into ~output_dir with write(path): the path on success,
  // the error otherwise.
  template <class Write>
  bool WriteFile(const char* name, std_srvs::Trigger::Response& response, Write write) {
    std::lock_guard<std::mutex> lock(map_mutex_);
    response.success = false;
    response.message = "no map yet";
    if (!mapper_) return true;
    const std::string path = output_dir_ + "/" + name;
    try {
      write(path);
      response.success = true;
      response.message = path;
    } catch (const std::exception& e) {
      response.message = e.what();
    }
    return true;
  }

  bool GenerateMesh(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    return WriteFile("mesh.ply", response, [this](const std::string& path) { WritePly(path, mapper_->ExtractMesh()); });
  }

  // The map file (docs/map_format.md), for confmap mesh / info / merge or a later resume.
  bool SaveMap(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response) {
    return WriteFile("map.cmap", response, [this](const std::string& path) {
      mapper_->SaveMap(path, static_cast<int64_t>(fused_.load()), last_stamp_);
    });
  }

  // The next view (plan/view_planner.h) as the plan's last pose, the path there before it; an
  // empty plan (and a warning) when there is no map, no ESDF or no reachable view.
  bool PlanNextView(nav_msgs::GetPlan::Request& request, nav_msgs::GetPlan::Response& response) {
    std::lock_guard<std::mutex> lock(map_mutex_);
    response.plan.header.frame_id = world_frame_;
    response.plan.header.stamp = ::ros::Time::now();
    if (!mapper_ || !options_.esdf.enabled) {
      ROS_WARN("confmap_node: plan_next_view: %s", !mapper_ ? "no map yet" : "the ESDF is off (mapper/esdf/enabled)");
      return true;
    }
    const bool from_request = !request.start.header.frame_id.empty();
    if (from_request && request.start.header.frame_id != world_frame_) {
      ROS_WARN("confmap_node: plan_next_view: start is in %s, give it in %s", request.start.header.frame_id.c_str(),
               world_frame_.c_str());
      return true;
    }
    const auto& p = request.start.pose.position;
    const Eigen::Vector3d start = from_request ? Eigen::Vector3d(p.x, p.y, p.z) : last_position_;
    const Eigen::Vector3d origin = mapper_->origin().vector();
    mapper_->UpdateEsdf();
    Timer timer;
    const ViewDecision decision = inspection_.Next(InspectedMapOf(*mapper_), start, decisions_++);
    candidates_pub_.publish(CandidateMarkers(decision, origin, world_frame_, response.plan.header.stamp));
    if (!decision.found) {
      ROS_WARN("confmap_node: plan_next_view: none of %zu candidates is reachable from (%.2f, %.2f, %.2f)",
               decision.candidates.size(), start.x(), start.y(), start.z());
      return true;
    }
    Transform T_world_view = decision.chosen.T_world_cam;
    T_world_view.translation() += origin;
    geometry_msgs::PoseStamped pose;
    pose.header = response.plan.header;
    pose.pose = ToPose(T_world_view);
    for (const Eigen::Vector3f& q : decision.path.points) {
      geometry_msgs::PoseStamped waypoint = pose;  // facing the view's way
      waypoint.pose.position.x = q.x() + origin.x(), waypoint.pose.position.y = q.y() + origin.y();
      waypoint.pose.position.z = q.z() + origin.z();
      response.plan.poses.push_back(waypoint);
    }
    response.plan.poses.push_back(pose);
    next_view_pub_.publish(pose);
    view_path_pub_.publish(response.plan);
    ROS_INFO("confmap_node: next view at (%.2f, %.2f, %.2f), %.1f m away, utility %.3f (frontier %.3f, confidence "
             "gain %.3f), planned in %.0f ms",
             pose.pose.position.x, pose.pose.position.y, pose.pose.position.z, decision.path.length,
             decision.chosen.utility, decision.chosen.frontier, decision.chosen.confidence_gain, 1e3 * timer.Seconds());
    return true;
  }

  bool ClearMap(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(map_mutex_);
    if (mapper_ && depth_camera_) mapper_ = std::make_unique<Mapper>(options_, *depth_camera_);
    else if (mapper_) mapper_ = std::make_unique<Mapper>(options_, *mapper_->rig());
    inspection_.Clear();
    ROS_INFO("confmap_node: map cleared");
    return true;
  }

  ::ros::NodeHandle& nh_;
  MapperOptions options_;
  ViewPlannerOptions planner_options_;
  // What the fused views have looked through and the confidence they got, under map_mutex_.
  Inspection inspection_;
  std::string world_frame_, pose_source_, output_dir_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener tf_listener_;
  message_filters::Subscriber<sensor_msgs::Image> left_sub_, right_sub_;
  message_filters::Synchronizer<SyncPolicy> sync_;
  ::ros::Subscriber info_subs_[2], odom_sub_, depth_sub_, confidence_sub_;
  bool depth_mode_ = false;
  ConfidenceConvention confidence_convention_ = ConfidenceConvention::kUnit;
  std::optional<PinholeCamera> depth_camera_;  // depth mode, once camera_info came (set under map_mutex_)
  std::mutex pairing_mutex_;                   // the depth and confidence images waiting for each other
  std::deque<ImagePtr> waiting_depth_, confidence_;
  ::ros::WallTime last_confidence_;
  bool stand_in_said_ = false;
  ::ros::Publisher mesh_pub_, voxels_pub_, esdf_pub_, depth_pub_, confidence_pub_;
  ::ros::ServiceServer generate_srv_, clear_srv_, save_srv_, plan_srv_;
  ::ros::Publisher next_view_pub_, view_path_pub_, candidates_pub_;
  int decisions_ = 0;                                         // under map_mutex_
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();   // of the last fused camera, under map_mutex_
  ::ros::WallTimer publish_timer_;

  std::mutex info_mutex_, odom_mutex_, pending_mutex_, map_mutex_;
  sensor_msgs::CameraInfoConstPtr info_[2];
  std::deque<StampedPose> odom_;
  std::string odom_child_;  // child_frame_id of the odometry (under odom_mutex_)
  std::pair<ImagePtr, ImagePtr> pending_;
  std::condition_variable pending_cv_;
  bool stop_ = false;
  std::unique_ptr<Mapper> mapper_;
  std::atomic<std::size_t> fused_{0}, dropped_{0}, no_pose_{0}, unusable_{0};
  double fuse_ms_ = 0;
  double last_stamp_ = 0;  // of the last fused frame, seconds (under map_mutex_)
  std::thread worker_;
};

}  // namespace
}  // namespace confmap::ros1

int main(int argc, char** argv) {
  ::ros::init(argc, argv, "confmap_node");
  ::ros::NodeHandle nh, pnh("~");
  try {
    confmap::ros1::MappingNode node(nh, pnh);
    ::ros::AsyncSpinner spinner(2);
    spinner.start();
    ::ros::waitForShutdown();
  } catch (const std::exception& e) {
    ROS_FATAL("confmap_node: %s", e.what());
    return 1;
  }
  return 0;
}
