#include "confmap/sim/render.h"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "confmap/sim/trajectory.h"
#include "confmap/sim/worlds.h"

namespace confmap::sim {
namespace {

CameraRig SmallRig(int width = 160, int height = 120) {
  CameraOptions o;
  o.width = width;
  o.height = height;
  return MakeRig(o);
}

Scene TexturedWall(double distance) {
  Scene scene;
  scene.Add(std::make_shared<Plane>(Eigen::Vector3d(0, 0, distance), Eigen::Vector3d(0, 0, -1)),
            Material{Region::kWall, 0.5, 0.6, 0.4, 0.005, 0.3});
  return scene;
}

ImageOptions Noiseless() {
  ImageOptions o;
  o.read_noise = 0;
  o.shot_noise = 0;
  return o;
}

// Standard deviation of the pixels in the central half of the image.
double CentralContrast(const cv::Mat& image) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(image(cv::Rect(image.cols / 4, image.rows / 4, image.cols / 2, image.rows / 2)), mean, stddev);
  return stddev[0];
}

TEST(Render, DefaultCameraIsTheDocumentedOne) {
  const CameraRig rig = MakeRig(CameraOptions{});
  EXPECT_EQ(rig.camera.width, 720);
  EXPECT_EQ(rig.camera.height, 540);
  EXPECT_DOUBLE_EQ(rig.camera.fx, 360.0);  // 90° horizontal field of view
  EXPECT_DOUBLE_EQ(rig.camera.fy, 360.0);
  EXPECT_DOUBLE_EQ(rig.camera.cx, 359.5);
  EXPECT_DOUBLE_EQ(rig.camera.cy, 269.5);
  EXPECT_DOUBLE_EQ(rig.baseline, 0.1);
  EXPECT_NEAR(2 * std::atan((rig.camera.cy + 0.5) / rig.camera.fy) * 180 / M_PI, 73.74, 0.01);  // vertical
}

TEST(Render, SameSeedSameImagesAndTheNoiseSeedOnlyChangesTheNoise) {
  const World tank = MakeTank(TankOptions{}, 4);
  const CameraRig rig = SmallRig();
  const Transform pose = LookPose({10, 1.5, 0.9}, -1.0, 0.28);
  const StereoFrame a = RenderStereo(tank.scene, rig, pose, ImageOptions{}, 11);
  const StereoFrame b = RenderStereo(tank.scene, rig, pose, ImageOptions{}, 11);
  const StereoFrame c = RenderStereo(tank.scene, rig, pose, ImageOptions{}, 12);
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.left, c.left, cv::NORM_L1), 0);
  cv::Mat diff;
  cv::absdiff(a.left, c.left, diff);
  EXPECT_LT(cv::mean(diff)[0], 4.0);  // a noise's worth, not a different picture
  EXPECT_EQ(cv::norm(a.depth, c.depth, cv::NORM_INF), 0);
  // Nor does the thread count matter.
  ImageOptions one_thread;
  one_thread.threads = 1;
  EXPECT_EQ(cv::norm(RenderStereo(tank.scene, rig, pose, one_thread, 11).right, a.right, cv::NORM_INF), 0);
  // A different world seed gives a different texture.
  const World other = MakeTank(TankOptions{}, 5);
  const StereoFrame d = RenderStereo(other.scene, rig, pose, ImageOptions{}, 11);
  cv::absdiff(a.left, d.left, diff);
  EXPECT_GT(cv::mean(diff)[0], 5.0);
}

TEST(Render, GroundTruthDepthIsTheAnalyticRayCast) {
  const World tank = MakeTank(TankOptions{}, 1);
  const CameraRig rig = SmallRig();
  for (const Transform& pose : {LookPose({10, 1.5, 0.9}, -1.0, 0.28), LookPose({24, 1.5, 0.9}, -1.3, 0.28)}) {
    const StereoFrame frame = RenderStereo(tank.scene, rig, pose, ImageOptions{}, 1);
    const cv::Mat expected = RenderDepth(tank.scene, rig.camera, pose);
    EXPECT_EQ(cv::norm(frame.depth, expected, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(frame.regions, RenderRegions(tank.scene, rig.camera, pose), cv::NORM_INF), 0);
  }
  // Supersampling changes the pixels' colour, not their ground truth.
  ImageOptions supersampled;
  supersampled.supersample = 2;
  const Transform pose = LookPose({10, 1.5, 0.9}, -1.0, 0.28);
  const StereoFrame fine = RenderStereo(tank.scene, rig, pose, supersampled, 1);
  EXPECT_EQ(cv::norm(fine.depth, RenderDepth(tank.scene, rig.camera, pose), cv::NORM_INF), 0);
  cv::Mat diff;
  cv::absdiff(fine.left, RenderStereo(tank.scene, rig, pose, ImageOptions{}, 1).left, diff);
  EXPECT_LT(cv::mean(diff)[0], 10.0);
  // And against geometry written out: a fronto-parallel wall 2 m away.
  const StereoFrame wall = RenderStereo(TexturedWall(2.0), rig, Transform::Identity(), ImageOptions{}, 1);
  double lo, hi;
  cv::minMaxLoc(wall.depth, &lo, &hi);
  EXPECT_NEAR(lo, 2.0, 1e-6);
  EXPECT_NEAR(hi, 2.0, 1e-6);
}

TEST(Render, RightImageIsTheLeftShiftedByTheDisparity) {
  // Z = 2 m, f = 80 px (160 px wide, 90°), B = 0.1 m: d = f·B/Z = 4 px.
  const CameraRig rig = SmallRig();
  const StereoFrame frame = RenderStereo(TexturedWall(2.0), rig, Transform::Identity(), Noiseless(), 1);
  const cv::Rect inner(20, 20, 120, 80);
  auto shift_error = [&](int d) {
    cv::Mat a, b;
    frame.left(inner).convertTo(a, CV_32F);
    frame.right(inner - cv::Point(d, 0)).convertTo(b, CV_32F);
    return cv::norm(a, b, cv::NORM_L1) / inner.area();
  };
  EXPECT_LT(shift_error(4), 1.5);  // lighting differs a little: the light sits between the cameras
  for (int d : {2, 3, 5, 6}) EXPECT_GT(shift_error(d), 2 * shift_error(4)) << d;
}

TEST(Render, TurbidityLowersContrastWithDistance) {
  const CameraRig rig = SmallRig();
  auto contrast = [&](double turbidity, double distance) {
    ImageOptions o = Noiseless();
    o.turbidity = turbidity;
    return CentralContrast(RenderStereo(TexturedWall(distance), rig, Transform::Identity(), o, 1).left);
  };
  const double clear_near = contrast(0.02, 1.0), clear_far = contrast(0.02, 4.0);
  const double turbid_near = contrast(0.8, 1.0), turbid_far = contrast(0.8, 4.0);
  EXPECT_LT(turbid_far, clear_far);
  EXPECT_LT(turbid_near, clear_near);
  // The loss grows with distance: e^(−2β·Δr) on the light's and the view's way, ≈ e^(−4.8) here.
  EXPECT_LT(turbid_far / turbid_near, 0.25 * clear_far / clear_near);
  // Backscatter fills in the far image: its mean stays up although the surface is barely lit.
  ImageOptions o = Noiseless();
  o.turbidity = 0.8;
  EXPECT_GT(cv::mean(RenderStereo(TexturedWall(8.0), rig, Transform::Identity(), o, 1).left)[0],
            0.8 * 255 * (1 - std::exp(-o.backscatter)));
}

// Mean squared Sobel gradient over the pixels of `region`, away from its borders.
double GradientEnergy(const StereoFrame& frame, Region region) {
  cv::Mat gx, gy;
  cv::Sobel(frame.left, gx, CV_32F, 1, 0);
  cv::Sobel(frame.left, gy, CV_32F, 0, 1);
  const cv::Mat energy = gx.mul(gx) + gy.mul(gy);
  cv::Mat mask = frame.regions == static_cast<int>(region);
  cv::erode(mask, mask, cv::Mat::ones(7, 7, CV_8U), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, 0);
  EXPECT_GT(cv::countNonZero(mask), 2000) << EnumToString(region);
  return cv::mean(energy, mask)[0];
}

TEST(Render, DarkFloorPatchHasFarLessTextureThanWallsAndFloor) {
  const World tank = MakeTank(TankOptions{}, 1);
  const CameraRig rig = SmallRig(360, 270);
  // Over the patch (x 12.6–16.6 m along the y = 0 wall), looking at it and the wall behind it;
  // and further on, looking down at plain floor.
  const StereoFrame over_patch = RenderStereo(tank.scene, rig, LookPose({13.0, 1.5, 0.9}, -1.0, 0.28), ImageOptions{}, 1);
  const StereoFrame over_floor = RenderStereo(tank.scene, rig, LookPose({30.0, 1.5, 0.9}, -1.0, 0.6), ImageOptions{}, 1);
  const double patch = GradientEnergy(over_patch, Region::kTexturePoor);
  const double wall = GradientEnergy(over_patch, Region::kWall), floor = GradientEnergy(over_floor, Region::kFloor);
  EXPECT_LT(patch, 0.1 * wall);
  EXPECT_LT(patch, 0.1 * floor);
  // What is left on the patch is mostly sensor noise: the Sobel pair turns variance σ² into 24 σ².
  const double noise_variance = 1.5 * 1.5 + 0.05 * 30;  // read noise, and shot noise at ~30 DN
  EXPECT_LT(patch, 2 * 24 * noise_variance);
}

}  // namespace
}  // namespace confmap::sim
