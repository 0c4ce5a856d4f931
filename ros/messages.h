// ROS 1 messages to and from confmap's types: images through cv_bridge, camera_info pairs to a
// stereo calibration (the ROS stereo convention), pose messages to T_world_child. A thin layer:
// what the messages mean is ROS's, what the map does with them is the pipeline's.
#pragma once

#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <opencv2/core.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/Marker.h>

#include "confmap/core/camera.h"
#include "confmap/core/mesh.h"
#include "confmap/pipeline/depth_input.h"
#include "confmap/stereo/calibration.h"

namespace confmap::ros1 {

// 8-bit grey from any encoding cv_bridge knows (mono8, mono16, bgr8, rgb8, bayer_*, …) or from a
// compressed image. Throws confmap::Error naming `what` when the encoding or data are unusable.
cv::Mat ToGrey(const sensor_msgs::Image& image, const std::string& what);
cv::Mat ToGrey(const sensor_msgs::CompressedImage& image, const std::string& what);

// The rig described by a left and a right camera_info. Rectified pairs (zero D, identity R) give
// the rectified cameras of P, with the baseline from the right P[3] = −fx·B; raw pairs give K and D
// of each camera and x_right = R_r⁻¹ (R_l x_left − (B, 0, 0)). `what` names the topics in errors.
StereoCalibration CalibrationFromCameraInfo(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                                            const std::string& what);

// The pinhole camera of a depth image's camera_info: its projection matrix P (the camera the
// image is in after registration or rectification), or K where P is zero. Throws naming `what`
// when neither holds positive focal lengths or the size is zero.
PinholeCamera CameraFromCameraInfo(const sensor_msgs::CameraInfo& info, const std::string& what);

// A depth image in metres (CV_32F) from 32FC1 metres or 16UC1 (or mono16) millimetres, the
// depth_image_proc conventions; non-finite or negative metres become 0 and are counted. Throws
// naming `what` and the encoding for any other encoding.
cv::Mat DepthFromImage(const sensor_msgs::Image& image, const std::string& what, DepthInputCounts& counts);

// A 32FC1 confidence image in `convention` as [0, 1] (CV_32F). Throws naming `what` and the
// encoding for any other encoding.
cv::Mat ConfidenceFromImage(const sensor_msgs::Image& image, ConfidenceConvention convention, const std::string& what,
                            DepthInputCounts& counts);

// A left or right camera_info of the rectified pinhole camera (zero D, identity R; the right one
// with P[3] = −fx·B).
sensor_msgs::CameraInfo RectifiedCameraInfo(const PinholeCamera& camera, double baseline, bool right, const std::string& frame_id);

Transform FromPose(const geometry_msgs::Pose& pose);
// A pose that can be taken as rigid: finite position and quaternion, the quaternion of unit length
// within 1e-3 (as the TUM and EuRoC readers ask).
bool IsRigidPose(const geometry_msgs::Pose& pose);
bool IsRigidPose(const geometry_msgs::Transform& transform);
Transform FromTransform(const geometry_msgs::Transform& transform);
geometry_msgs::Pose ToPose(const Transform& T);
geometry_msgs::Transform ToTransform(const Transform& T);

// The mesh as one TRIANGLE_LIST marker (three points per triangle), each vertex coloured on the
// VIBGYOR scale by its confidence over [confidence_min, confidence_max].
visualization_msgs::Marker MeshMarker(const Mesh& mesh, const std::string& frame_id, float confidence_min, float confidence_max);

// Surface voxels (ExtractSurfaceVoxels) as fields x y z rgb confidence weight.
sensor_msgs::PointCloud2 SurfaceVoxelCloud(const PointCloud& voxels, const std::string& frame_id);

// The ESDF voxels (ExtractEsdfCloud) of the layer that holds height z, as fields x y z distance.
sensor_msgs::PointCloud2 EsdfSliceCloud(const PointCloud& esdf, float z, float voxel_size, const std::string& frame_id);

}  // namespace confmap::ros1
