#include "ros/messages.h"

#include <cmath>

#include <cv_bridge/cv_bridge.h>
#include <Eigen/Geometry>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "confmap/core/colormap.h"
#include "confmap/core/error.h"

namespace confmap::ros1 {
namespace {

cv::Mat Grey(const cv_bridge::CvImagePtr& image, const std::string& what) {
  if (!image || image->image.empty()) Fail("{}: empty image", what);
  return image->image;
}

bool AllZero(const std::vector<double>& d) {
  for (double x : d)
    if (x != 0.0) return false;
  return true;
}

bool IsIdentity(const boost::array<double, 9>& R) {
  for (int i = 0; i < 9; ++i)
    if (std::abs(R[i] - (i % 4 == 0 ? 1.0 : 0.0)) > 1e-9) return false;
  return true;
}

CameraCalibration RawCamera(const sensor_msgs::CameraInfo& info, const std::string& what) {
  CameraCalibration c;
  c.K = cv::Matx33d(info.K.data());
  c.size = cv::Size(static_cast<int>(info.width), static_cast<int>(info.height));
  c.distortion = info.D;
  if (info.distortion_model == "equidistant") {
    c.model = DistortionModel::kEquidistant;
  } else if (info.distortion_model == "plumb_bob" || info.distortion_model == "rational_polynomial" ||
             info.distortion_model.empty()) {
    c.model = DistortionModel::kRadtan;
  } else {
    Fail("{}: distortion_model '{}' is not one of plumb_bob, rational_polynomial, equidistant", what, info.distortion_model);
  }
  return c;
}

}  // namespace

cv::Mat ToGrey(const sensor_msgs::Image& image, const std::string& what) {
  try {
    return Grey(cv_bridge::toCvCopy(image, "mono8"), what);
  } catch (const cv_bridge::Exception& e) {
    Fail("{}: cannot convert a {} image to grey ({})", what, image.encoding, e.what());
  } catch (const cv::Exception& e) {
    Fail("{}: cannot convert a {} image to grey ({})", what, image.encoding, e.what());
  }
}

cv::Mat ToGrey(const sensor_msgs::CompressedImage& image, const std::string& what) {
  try {
    const cv_bridge::CvImagePtr decoded = cv_bridge::toCvCopy(image, "mono8");
    if (!decoded || decoded->image.empty())
      Fail("{}: cannot decode a '{}' compressed image of {} bytes", what, image.format, image.data.size());
    return decoded->image;
  } catch (const cv_bridge::Exception& e) {
    Fail("{}: cannot decode a '{}' compressed image ({})", what, image.format, e.what());
  } catch (const cv::Exception& e) {
    Fail("{}: cannot decode a '{}' compressed image ({})", what, image.format, e.what());
  }
}

StereoCalibration CalibrationFromCameraInfo(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                                            const std::string& what) {
  StereoCalibration c;
  c.source = what;
  if (left.width != right.width || left.height != right.height)
    Fail("{}: left is {}x{}, right {}x{}", what, left.width, left.height, right.width, right.height);
  const double fx = right.P[0];
  if (!(fx > 0)) Fail("{}: the right camera_info has no projection matrix P (P[0] = {})", what, fx);
  const double baseline = -right.P[3] / fx;  // ROS: right P[3] = −fx·B
  if (!(baseline > 0))
    Fail("{}: the right P[3] = {} gives no positive baseline (the ROS stereo convention has P[3] = −fx·B)", what, right.P[3]);
  const bool rectified = AllZero(left.D) && AllZero(right.D) && IsIdentity(left.R) && IsIdentity(right.R);
  if (rectified) {
    // Images already rectified: the cameras of P, parallel and offset along x.
    for (auto* cam : {&c.cam0, &c.cam1}) {
      const auto& P = cam == &c.cam0 ? left.P : right.P;
      cam->K = cv::Matx33d(P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10]);
      cam->size = cv::Size(static_cast<int>(left.width), static_cast<int>(left.height));
    }
    c.T = cv::Vec3d(-baseline, 0, 0);
  } else {
    c.cam0 = RawCamera(left, what + " (left)");
    c.cam1 = RawCamera(right, what + " (right)");
    const cv::Matx33d R_l(left.R.data()), R_r(right.R.data());
    c.R = R_r.t() * R_l;
    c.T = R_r.t() * cv::Vec3d(-baseline, 0, 0);
  }
  ValidateStereoCalibration(c);
  return c;
}

PinholeCamera CameraFromCameraInfo(const sensor_msgs::CameraInfo& info, const std::string& what) {
  const bool has_p = info.P[0] > 0 && info.P[5] > 0;
  PinholeCamera camera{has_p ? info.P[0] : info.K[0], has_p ? info.P[5] : info.K[4], has_p ? info.P[2] : info.K[2],
                       has_p ? info.P[6] : info.K[5], static_cast<int>(info.width), static_cast<int>(info.height)};
  if (!(camera.fx > 0 && camera.fy > 0))
    Fail("{}: neither P nor K holds positive focal lengths (P[0] = {}, K[0] = {})", what, info.P[0], info.K[0]);
  if (info.width == 0 || info.height == 0) Fail("{}: the image size is {}x{}", what, info.width, info.height);
  camera.Validate(what.c_str());
  return camera;
}

namespace {

// The message's pixels without a copy (the caller converts them into an image of its own).
cv::Mat PixelsOf(const sensor_msgs::Image& image, int type, const std::string& what) {
  const std::size_t row = image.width * CV_ELEM_SIZE(type);
  if (image.step < row || image.data.size() < static_cast<std::size_t>(image.step) * image.height)
    Fail("{}: the image's data ({} bytes, step {}) is too short for {}x{} {}", what, image.data.size(), image.step, image.width,
         image.height, image.encoding);
  if (image.is_bigendian) Fail("{}: big-endian {} images are not supported", what, image.encoding);
  return cv::Mat(static_cast<int>(image.height), static_cast<int>(image.width), type,
                 const_cast<uint8_t*>(image.data.data()), image.step);
}

}  // namespace

cv::Mat DepthFromImage(const sensor_msgs::Image& image, const std::string& what, DepthInputCounts& counts) {
  if (image.encoding == "32FC1") return DepthInMetres(PixelsOf(image, CV_32F, what), what, counts);
  if (image.encoding == "16UC1" || image.encoding == "mono16")
    return DepthInMetres(PixelsOf(image, CV_16U, what), what, counts);
  Fail("{}: encoding '{}' is not a depth encoding (32FC1 metres or 16UC1 millimetres)", what, image.encoding);
}

cv::Mat ConfidenceFromImage(const sensor_msgs::Image& image, ConfidenceConvention convention, const std::string& what,
                            DepthInputCounts& counts) {
  if (image.encoding != "32FC1")
    Fail("{}: encoding '{}' is not a confidence encoding (32FC1, {})", what, image.encoding, EnumToString(convention));
  return ConfidenceToUnit(PixelsOf(image, CV_32F, what), convention, what, counts);
}

sensor_msgs::CameraInfo RectifiedCameraInfo(const PinholeCamera& camera, double baseline, bool right,
                                            const std::string& frame_id) {
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame_id;
  info.width = camera.width;
  info.height = camera.height;
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {camera.fx, 0, camera.cx, right ? -camera.fx * baseline : 0.0, 0, camera.fy, camera.cy, 0, 0, 0, 1, 0};
  return info;
}

Transform FromPose(const geometry_msgs::Pose& pose) {
  Transform T = Transform::Identity();
  T.linear() = Eigen::Quaterniond(pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

bool IsRigidPose(const geometry_msgs::Pose& pose) {
  const auto& p = pose.position;
  const auto& q = pose.orientation;
  const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::abs(norm - 1.0) <= 1e-3;
}

bool IsRigidPose(const geometry_msgs::Transform& t) {
  geometry_msgs::Pose pose;
  pose.position.x = t.translation.x, pose.position.y = t.translation.y, pose.position.z = t.translation.z;
  pose.orientation = t.rotation;
  return IsRigidPose(pose);
}

Transform FromTransform(const geometry_msgs::Transform& t) {
  geometry_msgs::Pose pose;
  pose.position.x = t.translation.x, pose.position.y = t.translation.y, pose.position.z = t.translation.z;
  pose.orientation = t.rotation;
  return FromPose(pose);
}

geometry_msgs::Pose ToPose(const Transform& T) {
  const Eigen::Quaterniond q(T.rotation());
  geometry_msgs::Pose pose;
  pose.position.x = T.translation().x(), pose.position.y = T.translation().y(), pose.position.z = T.translation().z();
  pose.orientation.w = q.w(), pose.orientation.x = q.x(), pose.orientation.y = q.y(), pose.orientation.z = q.z();
  return pose;
}

geometry_msgs::Transform ToTransform(const Transform& T) {
  const geometry_msgs::Pose pose = ToPose(T);
  geometry_msgs::Transform t;
  t.translation.x = pose.position.x, t.translation.y = pose.position.y, t.translation.z = pose.position.z;
  t.rotation = pose.orientation;
  return t;
}

visualization_msgs::Marker MeshMarker(const Mesh& mesh, const std::string& frame_id, float confidence_min,
                                      float confidence_max) {
  visualization_msgs::Marker marker;
  marker.header.frame_id = frame_id;
  marker.ns = "confmap";
  marker.type = visualization_msgs::Marker::TRIANGLE_LIST;
  marker.action = visualization_msgs::Marker::ADD;
  marker.pose.orientation.w = 1.0;
  // The vertices are relative to the map origin; the marker's pose carries it, in double.
  marker.pose.position.x = mesh.origin.x(), marker.pose.position.y = mesh.origin.y(), marker.pose.position.z = mesh.origin.z();
  marker.scale.x = marker.scale.y = marker.scale.z = 1.0;
  marker.color.a = 1.0;
  marker.points.reserve(3 * mesh.triangles.size());
  marker.colors.reserve(3 * mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& v = mesh.vertices[t[k]];
      geometry_msgs::Point p;
      p.x = v.x(), p.y = v.y(), p.z = v.z();
      marker.points.push_back(p);
      const Rgb c = Vibgyor(mesh.confidence.empty() ? NAN : mesh.confidence[t[k]], confidence_min, confidence_max);
      std_msgs::ColorRGBA color;
      color.r = c[0] / 255.0f, color.g = c[1] / 255.0f, color.b = c[2] / 255.0f, color.a = 1.0f;
      marker.colors.push_back(color);
    }
  return marker;
}

sensor_msgs::PointCloud2 SurfaceVoxelCloud(const PointCloud& voxels, const std::string& frame_id) {
  sensor_msgs::PointCloud2 cloud;
  cloud.header.frame_id = frame_id;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2Fields(8, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z", 1,
                                sensor_msgs::PointField::FLOAT32, "rgb", 1, sensor_msgs::PointField::FLOAT32, "confidence", 1,
                                sensor_msgs::PointField::FLOAT32, "weight", 1, sensor_msgs::PointField::FLOAT32,
                                "distance_std", 1, sensor_msgs::PointField::FLOAT32, "observations", 1,
                                sensor_msgs::PointField::FLOAT32);
  modifier.resize(voxels.points.size());
  const std::vector<float>* confidence = nullptr;
  const std::vector<float>* weight = nullptr;
  const std::vector<float>* spread = nullptr;
  const std::vector<float>* observations = nullptr;
  for (const auto& p : voxels.properties) {
    if (p.name == "confidence") confidence = &p.values;
    if (p.name == "weight") weight = &p.values;
    if (p.name == "distance_std") spread = &p.values;
    if (p.name == "observations") observations = &p.values;
  }
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z"), c(cloud, "confidence"), w(cloud, "weight");
  sensor_msgs::PointCloud2Iterator<float> s(cloud, "distance_std"), n(cloud, "observations");
  sensor_msgs::PointCloud2Iterator<uint8_t> rgb(cloud, "rgb");  // packed b g r (RViz's order)
  for (std::size_t i = 0; i < voxels.points.size(); ++i, ++x, ++y, ++z, ++c, ++w, ++s, ++n, ++rgb) {
    const Eigen::Vector3f p = (voxels.points[i].cast<double>() + voxels.origin).cast<float>();  // world, as the frame
    *x = p.x(), *y = p.y(), *z = p.z();
    *c = confidence ? (*confidence)[i] : NAN;
    *w = weight ? (*weight)[i] : NAN;
    *s = spread ? (*spread)[i] : NAN;
    *n = observations ? (*observations)[i] : NAN;
    const Rgb colour = voxels.colors.empty() ? Rgb{128, 128, 128} : voxels.colors[i];
    rgb[0] = colour[2], rgb[1] = colour[1], rgb[2] = colour[0], rgb[3] = 0;
  }
  return cloud;
}

sensor_msgs::PointCloud2 EsdfSliceCloud(const PointCloud& esdf, float z_slice, float voxel_size, const std::string& frame_id) {
  const std::vector<float>* distance = nullptr;
  for (const auto& p : esdf.properties)
    if (p.name == "distance") distance = &p.values;
  std::vector<std::size_t> kept;
  // The one layer of voxels that holds the (world) height, in the map's frame.
  const float layer = std::floor(static_cast<float>(z_slice - esdf.origin.z()) / voxel_size);
  for (std::size_t i = 0; i < esdf.points.size() && distance; ++i)
    if (std::floor(esdf.points[i].z() / voxel_size) == layer) kept.push_back(i);
  sensor_msgs::PointCloud2 cloud;
  cloud.header.frame_id = frame_id;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z", 1,
                                sensor_msgs::PointField::FLOAT32, "distance", 1, sensor_msgs::PointField::FLOAT32);
  modifier.resize(kept.size());
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z"), d(cloud, "distance");
  for (std::size_t i : kept) {
    const Eigen::Vector3f p = (esdf.points[i].cast<double>() + esdf.origin).cast<float>();
    *x = p.x(), *y = p.y(), *z = p.z(), *d = (*distance)[i];
    ++x, ++y, ++z, ++d;
  }
  return cloud;
}

}  // namespace confmap::ros1
