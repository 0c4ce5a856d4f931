// confmap_node: live mapping for RViz, a thin shell over the Mapper.
//   subscribes  left/image_raw, right/image_raw, left/camera_info, right/camera_info (relative:
//               remap them), poses from TF (~world_frame → the left image's frame_id) or `odom`
//   publishes   ~mesh (Marker TRIANGLE_LIST, VIBGYOR by confidence), ~surface_voxels and
//               ~esdf_slice (PointCloud2), ~depth and ~confidence (32FC1, per frame)
//   services    ~generate_mesh (writes ~output_dir/mesh.ply), ~save_map (~output_dir/map.cmap), ~clear_map
//   parameters  ~preset (realtime | quality | paper, applied first), ~config (a YAML file of the
//               Mapper's keys, as `confmap defaults run` prints under `mapper:`), ~mapper/... (the
//               same keys, overriding it), ~world_frame (world),
//               ~pose_source (tf | odom), ~publish_period (1 s), ~output_dir (.)
// It keeps up by fusing the newest pair and dropping older ones (a queue of one), and counts them.
#include <atomic>
#include <cstdio>
#include <optional>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include <boost/bind/bind.hpp>
#include <cv_bridge/cv_bridge.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <yaml-cpp/yaml.h>

#include "confmap/core/error.h"
#include "confmap/core/options.h"
#include "confmap/core/timer.h"
#include "confmap/esdf/esdf_query.h"
#include "confmap/io/euroc.h"
#include "confmap/io/ply.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"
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
  const bool preset_param = pnh.getParam("preset", preset_name);
  Preset preset = preset_param ? EnumFromString<Preset>(preset_name, pnh.resolveName("preset")) : kDefaultPreset;
  std::string config;
  YAML::Node root;
  if (pnh.getParam("config", config) && !config.empty()) {
    root = YAML::LoadFile(config);
    TakePreset(root, config, [&](const std::string& name, const std::string& where) {
      const Preset from_file = EnumFromString<Preset>(name, where);
      if (!preset_param) preset = from_file;
    });
  }
  ApplyPreset(preset, options);
  if (root) {
    OptionsReader reader(root["mapper"] ? root["mapper"] : root, config);
    VisitFields(reader, options);
    reader.Finish();
  }
  XmlRpc::XmlRpcValue mapper;
  if (pnh.getParam("mapper", mapper)) {
    OptionsReader reader(ToYaml(mapper), pnh.resolveName("mapper"));
    VisitFields(reader, options);
    reader.Finish();
  }
  CheckPresetInputs(preset, options.stereo, pnh.resolveName("mapper/stereo/raft/weights"));
  return options;
}

using ImagePtr = sensor_msgs::ImageConstPtr;
using SyncPolicy = message_filters::sync_policies::ApproximateTime<sensor_msgs::Image, sensor_msgs::Image>;

class MappingNode {
 public:
  MappingNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
      : nh_(nh), options_(LoadMapperOptions(pnh)), tf_listener_(tf_), left_sub_(nh, "left/image_raw", 2),
        right_sub_(nh, "right/image_raw", 2), sync_(SyncPolicy(5), left_sub_, right_sub_) {
    pnh.param<std::string>("world_frame", world_frame_, "world");
    pnh.param<std::string>("pose_source", pose_source_, "tf");
    pnh.param<std::string>("output_dir", output_dir_, ".");
    double period = 1.0;
    pnh.param("publish_period", period, 1.0);
    if (pose_source_ != "tf" && pose_source_ != "odom")
      Fail("{}: '{}' is not one of tf|odom", pnh.resolveName("pose_source"), pose_source_);
    if (!(period > 0)) Fail("{}: must be positive seconds, got {}", pnh.resolveName("publish_period"), period);
    info_subs_[0] = nh.subscribe("left/camera_info", 1, &MappingNode::SetLeftInfo, this);
    info_subs_[1] = nh.subscribe("right/camera_info", 1, &MappingNode::SetRightInfo, this);
    if (pose_source_ == "odom") odom_sub_ = nh.subscribe("odom", 50, &MappingNode::AddOdometry, this);
    sync_.registerCallback(boost::bind(&MappingNode::Offer, this, boost::placeholders::_1, boost::placeholders::_2));
    mesh_pub_ = pnh.advertise<visualization_msgs::Marker>("mesh", 1, true);
    voxels_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("surface_voxels", 1, true);
    esdf_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("esdf_slice", 1, true);
    depth_pub_ = pnh.advertise<sensor_msgs::Image>("depth", 1);
    confidence_pub_ = pnh.advertise<sensor_msgs::Image>("confidence", 1);
    generate_srv_ = pnh.advertiseService("generate_mesh", &MappingNode::GenerateMesh, this);
    clear_srv_ = pnh.advertiseService("clear_map", &MappingNode::ClearMap, this);
    save_srv_ = pnh.advertiseService("save_map", &MappingNode::SaveMap, this);
    publish_timer_ = nh.createWallTimer(::ros::WallDuration(period), &MappingNode::OnTimer, this);
    worker_ = std::thread([this] { Work(); });
    ROS_INFO("confmap_node: mapping %s and %s into %s, poses from %s, publishing every %.2f s, ESDF %s",
             left_sub_.getTopic().c_str(), right_sub_.getTopic().c_str(), world_frame_.c_str(), pose_source_.c_str(), period,
             options_.esdf.enabled ? "on" : "off");
  }

  ~MappingNode() {
    {
      std::lock_guard<std::mutex> lock(pending_mutex_);
      stop_ = true;
    }
    pending_cv_.notify_all();
    worker_.join();
    // rosconsole may already be shut down here: the closing figures go straight to stdout.
    std::printf("confmap_node: %zu frames fused, %zu dropped to keep up, %zu without a pose; %.1f ms per fused frame\n",
                fused_.load(), dropped_.load(), no_pose_.load(), fused_ ? fuse_ms_ / fused_ : 0.0);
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
    if (odom_.size() > 400) odom_.pop_front();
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
        Fuse(*pair.first, *pair.second);
      } catch (const std::exception& e) {
        ROS_ERROR_THROTTLE(5.0, "confmap_node: %s", e.what());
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
    std::vector<StampedPose> poses;
    {
      std::lock_guard<std::mutex> lock(odom_mutex_);
      poses.assign(odom_.begin(), odom_.end());
    }
    const double t = header.stamp.toSec();
    if (poses.empty() || t < poses.front().time - 1e-6 || t > poses.back().time + 1e-6) return std::nullopt;
    return InterpolatePose(poses, t, "odom", 1e-6);
  }

  // Builds the Mapper from the first camera_info pair (StereoRig::From: rectified cameras directly,
  // raw ones behind a rectifier with the config's rectify options).
  bool EnsureMapper() {
    if (mapper_) return true;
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
      last_stamp_ = left_msg.header.stamp.toSec();
      depth = mapper_->last_stereo().depth.clone();
      confidence = mapper_->last_stereo().confidence.clone();
    }
    const double ms = 1e3 * timer.Seconds();
    fuse_ms_ = fuse_ms_ + ms;
    ++fused_;
    std_msgs::Header header = left_msg.header;
    depth_pub_.publish(cv_bridge::CvImage(header, "32FC1", depth).toImageMsg());
    confidence_pub_.publish(cv_bridge::CvImage(header, "32FC1", confidence).toImageMsg());
    ROS_INFO_THROTTLE(5.0, "confmap_node: %zu frames fused (%.1f ms the last), %zu dropped to keep up, %zu without a pose",
                      fused_.load(), ms, dropped_.load(), no_pose_.load());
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

  bool ClearMap(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(map_mutex_);
    if (mapper_) mapper_ = std::make_unique<Mapper>(options_, *mapper_->rig());
    ROS_INFO("confmap_node: map cleared");
    return true;
  }

  ::ros::NodeHandle& nh_;
  MapperOptions options_;
  std::string world_frame_, pose_source_, output_dir_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener tf_listener_;
  message_filters::Subscriber<sensor_msgs::Image> left_sub_, right_sub_;
  message_filters::Synchronizer<SyncPolicy> sync_;
  ::ros::Subscriber info_subs_[2], odom_sub_;
  ::ros::Publisher mesh_pub_, voxels_pub_, esdf_pub_, depth_pub_, confidence_pub_;
  ::ros::ServiceServer generate_srv_, clear_srv_, save_srv_;
  ::ros::WallTimer publish_timer_;

  std::mutex info_mutex_, odom_mutex_, pending_mutex_, map_mutex_;
  sensor_msgs::CameraInfoConstPtr info_[2];
  std::deque<StampedPose> odom_;
  std::pair<ImagePtr, ImagePtr> pending_;
  std::condition_variable pending_cv_;
  bool stop_ = false;
  std::unique_ptr<Mapper> mapper_;
  std::atomic<std::size_t> fused_{0}, dropped_{0}, no_pose_{0};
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
