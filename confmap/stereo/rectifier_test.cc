#include "confmap/stereo/rectifier.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

const cv::Size kBoard(9, 6);  // inner corners of OpenCV's sample chessboard

bool FindCorners(const cv::Mat& grey, std::vector<cv::Point2f>& corners) {
  if (!cv::findChessboardCorners(grey, kBoard, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
    return false;
  cv::cornerSubPix(grey, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
  return true;
}

// The opencv-doc chessboard stereo set: calibrate the rig the way OpenCV's stereo_calib sample
// does, write it in OpenCV's format, read it back and rectify with it; the corners found in the two
// rectified images must then lie on the same rows.
TEST(StereoRectifier, ChessboardCornersShareRowsAfterCalibrateAndRectify) {
  const std::string dir = CONFMAP_OPENCV_SAMPLES_DIR;
  if (!fs::exists(dir + "/left01.jpg")) GTEST_SKIP() << "opencv-doc sample data not installed at " << dir;
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  std::vector<std::vector<cv::Point2f>> corners0, corners1;
  std::vector<std::vector<cv::Point3f>> board;
  cv::Size size;
  for (int i = 1; i <= 14; ++i) {
    const std::string suffix = (i < 10 ? "0" : "") + std::to_string(i) + ".jpg";
    cv::Mat l = cv::imread(dir + "/left" + suffix, cv::IMREAD_GRAYSCALE);
    cv::Mat r = cv::imread(dir + "/right" + suffix, cv::IMREAD_GRAYSCALE);
    if (l.empty() || r.empty()) continue;  // the set has no pair 10
    std::vector<cv::Point2f> c0, c1;
    if (!FindCorners(l, c0) || !FindCorners(r, c1)) continue;
    size = l.size();
    corners0.push_back(c0);
    corners1.push_back(c1);
    pairs.emplace_back(l, r);
    std::vector<cv::Point3f> object;
    for (int y = 0; y < kBoard.height; ++y)
      for (int x = 0; x < kBoard.width; ++x) object.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.0f);
    board.push_back(object);
  }
  ASSERT_EQ(pairs.size(), 13u);

  cv::Mat K0 = cv::initCameraMatrix2D(board, corners0, size, 0), K1 = cv::initCameraMatrix2D(board, corners1, size, 0);
  cv::Mat D0, D1, R, T, E, F;
  cv::stereoCalibrate(board, corners0, corners1, K0, D0, K1, D1, size, R, T, E, F,
                      cv::CALIB_FIX_ASPECT_RATIO + cv::CALIB_ZERO_TANGENT_DIST + cv::CALIB_USE_INTRINSIC_GUESS +
                          cv::CALIB_SAME_FOCAL_LENGTH + cv::CALIB_RATIONAL_MODEL + cv::CALIB_FIX_K3 +
                          cv::CALIB_FIX_K4 + cv::CALIB_FIX_K5,
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-5));
  StereoCalibration calibration;
  calibration.cam0.K = cv::Matx33d(K0);
  calibration.cam1.K = cv::Matx33d(K1);
  calibration.cam0.distortion.assign(D0.begin<double>(), D0.end<double>());
  calibration.cam1.distortion.assign(D1.begin<double>(), D1.end<double>());
  calibration.cam0.size = calibration.cam1.size = size;
  calibration.R = cv::Matx33d(R);
  calibration.T = cv::Vec3d(T);
  const fs::path file = fs::temp_directory_path() / ("confmap_chessboard_" + std::to_string(::getpid()) + ".yml");
  SaveStereoCalibration(file.string(), calibration);
  const StereoCalibration loaded = LoadStereoCalibration(file.string());
  fs::remove(file);

  // alpha 0 (the default: crop to pixels valid in both views) and alpha 1 (OpenCV's sample).
  for (double alpha : {0.0, 1.0}) {
    RectifyOptions options;
    options.alpha = alpha;
    const StereoRectifier rectifier(loaded, cv::Size(), options);
    EXPECT_GT(rectifier.camera().fx, 0);
    EXPECT_NEAR(rectifier.baseline(), cv::norm(T), 0.05 * cv::norm(T));
    // The raw corners mapped through the rectification (no re-detection), for comparison.
    double mapped_mean = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const auto p0 = rectifier.RectifyPoints(corners0[i], 0), p1 = rectifier.RectifyPoints(corners1[i], 1);
      for (std::size_t k = 0; k < p0.size(); ++k) mapped_mean += std::abs(p0[k].y - p1[k].y);
    }
    mapped_mean /= pairs.size() * kBoard.area();
    EXPECT_LT(mapped_mean, 0.3);
    std::vector<double> row_error;
    for (const auto& [l, r] : pairs) {
      const auto [rl, rr] = rectifier.Rectify(l, r);
      std::vector<cv::Point2f> c0, c1;
      if (!FindCorners(rl, c0) || !FindCorners(rr, c1)) continue;
      for (std::size_t k = 0; k < c0.size(); ++k) row_error.push_back(std::abs(c0[k].y - c1[k].y));
    }
    ASSERT_GE(row_error.size(), 10u * kBoard.area()) << "corners found in too few rectified pairs, alpha " << alpha;
    double mean = 0;
    for (double e : row_error) mean += e / row_error.size();
    std::sort(row_error.begin(), row_error.end());
    const double p99 = row_error[static_cast<std::size_t>(0.99 * (row_error.size() - 1))];
    std::printf("alpha %.0f: rectified row error over %zu corners: mean %.3f px, p99 %.3f px (raw corners mapped: "
                "mean %.3f px)\n", alpha, row_error.size(), mean, p99, mapped_mean);
    EXPECT_LT(mean, 0.3) << "alpha " << alpha;
    EXPECT_LT(p99, 1.0) << "alpha " << alpha;
  }
}

StereoCalibration SyntheticRig() {
  StereoCalibration c;
  c.source = "rig.yaml";
  c.cam0.K = c.cam1.K = cv::Matx33d(500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.cam0.distortion = c.cam1.distortion = {0, 0, 0, 0};
  c.cam0.size = c.cam1.size = cv::Size(640, 480);
  c.T = cv::Vec3d(-0.1, 0, 0);
  return c;
}

TEST(StereoRectifier, IdealRigKeepsFocalLengthAndBaseline) {
  const StereoRectifier rectifier(SyntheticRig());
  EXPECT_NEAR(rectifier.camera().fx, 500, 1e-6);
  EXPECT_NEAR(rectifier.baseline(), 0.1, 1e-9);
  const auto points = rectifier.RectifyPoints({{100.0f, 50.0f}}, 1);
  EXPECT_NEAR(points[0].x, 100.0f, 1e-3);
  EXPECT_NEAR(points[0].y, 50.0f, 1e-3);
}

TEST(StereoRectifier, EquidistantRigRectifies) {
  StereoCalibration c = SyntheticRig();
  c.cam0.model = c.cam1.model = DistortionModel::kEquidistant;
  c.cam0.distortion = c.cam1.distortion = {-0.01, 0.002, 0, 0};
  const StereoRectifier rectifier(c);
  EXPECT_GT(rectifier.camera().fx, 0);
  EXPECT_NEAR(rectifier.baseline(), 0.1, 1e-6);
  const auto [l, r] = rectifier.Rectify(cv::Mat(480, 640, CV_8U, cv::Scalar(100)), cv::Mat(480, 640, CV_8U, cv::Scalar(100)));
  EXPECT_EQ(l.size(), cv::Size(640, 480));
}

// SyntheticRig with distorted lenses of `model`, cam1 turned by `rotation` (Rodrigues) and offset by T.
StereoCalibration DistortedRig(DistortionModel model, const cv::Vec3d& rotation, const cv::Vec3d& T) {
  StereoCalibration c = SyntheticRig();
  c.cam0.model = c.cam1.model = model;
  c.cam0.distortion = {-0.05, 0.01, 0, 0};
  c.cam1.distortion = {-0.04, 0.008, 0, 0};
  cv::Rodrigues(rotation, c.R);
  c.T = T;
  return c;
}

// Points of one scene projected through each distorted camera must land on equal rows once
// rectified, for both lens models and both alpha settings.
TEST(StereoRectifier, ProjectedScenePointsShareRowsForBothLensModels) {
  for (DistortionModel model : {DistortionModel::kRadtan, DistortionModel::kEquidistant}) {
    StereoCalibration c = DistortedRig(model, cv::Vec3d(0.01, -0.02, 0.005), cv::Vec3d(-0.12, 0.003, 0.002));
    c.cam1.K = cv::Matx33d(505, 0, 325, 0, 505, 236, 0, 0, 1);
    std::vector<cv::Point3d> scene;
    for (double x = -0.6; x <= 0.6; x += 0.1)
      for (double y = -0.4; y <= 0.4; y += 0.1) scene.emplace_back(x, y, 1.5 + 0.3 * x);
    std::vector<cv::Point2d> raw0, raw1;
    const cv::Mat K0(c.cam0.K), K1(c.cam1.K), D0(c.cam0.distortion), D1(c.cam1.distortion);
    cv::Vec3d rvec;
    cv::Rodrigues(c.R, rvec);
    if (model == DistortionModel::kRadtan) {
      cv::projectPoints(scene, cv::Vec3d(), cv::Vec3d(), K0, D0, raw0);
      cv::projectPoints(scene, rvec, c.T, K1, D1, raw1);
    } else {
      cv::fisheye::projectPoints(scene, raw0, cv::Vec3d(), cv::Vec3d(), K0, D0);
      cv::fisheye::projectPoints(scene, raw1, rvec, c.T, K1, D1);
    }
    std::vector<cv::Point2f> p0(raw0.begin(), raw0.end()), p1(raw1.begin(), raw1.end());
    for (double alpha : {0.0, 1.0}) {
      const StereoRectifier rectifier(c, cv::Size(), RectifyOptions{alpha});
      const auto r0 = rectifier.RectifyPoints(p0, 0), r1 = rectifier.RectifyPoints(p1, 1);
      double worst = 0;
      for (std::size_t i = 0; i < r0.size(); ++i) {
        worst = std::max(worst, static_cast<double>(std::abs(r0[i].y - r1[i].y)));
        EXPECT_GT(r0[i].x - r1[i].x, 0.0f);  // positive disparity
      }
      EXPECT_LT(worst, 0.01) << EnumToString(model) << " alpha " << alpha;
      EXPECT_NEAR(rectifier.baseline(), cv::norm(c.T), 1e-6);
    }
  }
}

// A scene point moved into the rectified frame with T_cam0_rect and projected with the rectified
// camera must land where the raw, distorted projection lands once rectified: the transform the
// mapper composes into every pose.
TEST(StereoRectifier, RectifiedFrameTransformMatchesRectifiedPixels) {
  for (DistortionModel model : {DistortionModel::kRadtan, DistortionModel::kEquidistant}) {
    // A rig far enough from parallel that R1 ≠ I.
    const StereoCalibration c = DistortedRig(model, cv::Vec3d(0.03, -0.05, 0.02), cv::Vec3d(-0.12, 0.01, 0.008));
    std::vector<cv::Point3d> scene;
    for (double x = -0.5; x <= 0.5; x += 0.25)
      for (double y = -0.3; y <= 0.3; y += 0.15) scene.emplace_back(x, y, 2.0 - 0.4 * y);
    std::vector<cv::Point2d> raw;
    const cv::Mat K0(c.cam0.K), D0(c.cam0.distortion);
    if (model == DistortionModel::kRadtan)
      cv::projectPoints(scene, cv::Vec3d(), cv::Vec3d(), K0, D0, raw);
    else
      cv::fisheye::projectPoints(scene, raw, cv::Vec3d(), cv::Vec3d(), K0, D0);
    const StereoRectifier rectifier(c);
    const Transform T_rect_cam0 = rectifier.T_cam0_rect().inverse();
    EXPECT_GT((rectifier.T_cam0_rect().linear() - Eigen::Matrix3d::Identity()).norm(), 1e-3);
    const auto rectified = rectifier.RectifyPoints(std::vector<cv::Point2f>(raw.begin(), raw.end()), 0);
    for (std::size_t i = 0; i < scene.size(); ++i) {
      const Eigen::Vector2d p =
          rectifier.camera().Project(T_rect_cam0 * Eigen::Vector3d(scene[i].x, scene[i].y, scene[i].z));
      EXPECT_NEAR(p.x(), rectified[i].x, 0.02) << EnumToString(model) << " point " << i;
      EXPECT_NEAR(p.y(), rectified[i].y, 0.02) << EnumToString(model) << " point " << i;
    }
  }
}

TEST(StereoRectifier, RejectsWrongSizesAndLayouts) {
  const StereoRectifier rectifier(SyntheticRig());
  EXPECT_THROW(rectifier.Rectify(cv::Mat(480, 640, CV_8U), cv::Mat(479, 640, CV_8U)), Error);
  StereoCalibration swapped = SyntheticRig();
  swapped.T = cv::Vec3d(0.1, 0, 0);
  EXPECT_THROW(StereoRectifier{swapped}, Error);
  StereoCalibration vertical = SyntheticRig();
  vertical.T = cv::Vec3d(0, -0.1, 0);
  EXPECT_THROW(StereoRectifier{vertical}, Error);
  StereoCalibration no_size = SyntheticRig();
  no_size.cam0.size = no_size.cam1.size = cv::Size();
  EXPECT_THROW(StereoRectifier{no_size}, Error);
  EXPECT_NO_THROW(StereoRectifier(no_size, cv::Size(640, 480)));
}

}  // namespace
}  // namespace confmap
