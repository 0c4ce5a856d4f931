#include "confmap/stereo/stereo_rig.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "confmap/core/error.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

// A rectified pair as a simulator or a rectified data set states it: the same K twice, R = I, no
// distortion, cam1 0.12 m to the right.
StereoCalibration RectifiedCalibration() {
  StereoCalibration c;
  c.cam0.K = c.cam1.K = cv::Matx33d(400, 0, 319.5, 0, 400, 239.5, 0, 0, 1);
  c.cam0.distortion = c.cam1.distortion = {0, 0, 0, 0};
  c.cam0.size = c.cam1.size = cv::Size(640, 480);
  c.T = cv::Vec3d(-0.12, 0, 0);
  c.source = "rectified.yaml";
  return c;
}

TEST(StereoRig, RectifiedCalibrationIsUsedAsItIs) {
  const StereoCalibration c = RectifiedCalibration();
  ASSERT_TRUE(StereoRig::IsRectified(c));
  const StereoRig rig = StereoRig::From(c);
  EXPECT_FALSE(rig.rectifies());
  EXPECT_EQ(rig.camera().fx, 400);
  EXPECT_EQ(rig.camera().cy, 239.5);
  EXPECT_EQ(rig.size(), cv::Size(640, 480));
  EXPECT_DOUBLE_EQ(rig.baseline(), 0.12);
  EXPECT_TRUE(rig.T_cam0_rect().isApprox(Transform::Identity()));
  const cv::Mat left(480, 640, CV_8U, cv::Scalar(10)), right(480, 640, CV_8U, cv::Scalar(20));
  const auto [l, r] = rig.Rectify(left, right);
  EXPECT_EQ(l.data, left.data);  // no copy, no remap
  EXPECT_EQ(r.data, right.data);
  EXPECT_THROW(rig.Rectify(left, cv::Mat(240, 320, CV_8U)), Error);
}

// The control of the test above: each way a rig can depart from a rectified pair sends it through
// the rectifier, which then gives the rotation that undoes it.
TEST(StereoRig, AnyDepartureFromARectifiedPairIsRectified) {
  std::vector<StereoCalibration> departures(4, RectifiedCalibration());
  departures[0].cam0.distortion[0] = 0.01;
  const double a = 0.01;  // radians about y
  departures[1].R = cv::Matx33d(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a));
  departures[2].cam1.K(0, 2) += 1.0;
  departures[3].T[1] = 0.002;
  for (std::size_t i = 0; i < departures.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_FALSE(StereoRig::IsRectified(departures[i]));
    const StereoRig rig = StereoRig::From(departures[i]);
    EXPECT_TRUE(rig.rectifies());
    EXPECT_NEAR(rig.baseline(), cv::norm(departures[i].T), 1e-9);
  }
}

TEST(StereoRig, ImageSizeMustMatchTheCalibration) {
  const StereoCalibration c = RectifiedCalibration();
  EXPECT_NO_THROW(StereoRig::From(c, cv::Size(640, 480)));
  try {
    StereoRig::From(c, cv::Size(752, 480));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rectified.yaml"), std::string::npos) << e.what();
  }
  StereoCalibration no_size = c;
  no_size.cam0.size = no_size.cam1.size = cv::Size();
  EXPECT_THROW(StereoRig::From(no_size), Error);
  EXPECT_EQ(StereoRig::From(no_size, cv::Size(320, 240)).size(), cv::Size(320, 240));
  EXPECT_THROW(StereoRig::Rectified(StereoRig::From(c).camera(), 0.0), Error);
}

// Rows of `right` where patches around corners of `left` match best (normalised correlation over a
// band of ±`search` rows): their offsets from the corners' rows, for the matches that are clear.
std::vector<double> RowOffsets(const cv::Mat& left, const cv::Mat& right, int search) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(left, corners, 300, 0.01, 15);
  const int half = 7, max_disparity = 80;
  std::vector<double> offsets;
  for (const cv::Point2f& p : corners) {
    const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
    const cv::Rect patch(x - half, y - half, 2 * half + 1, 2 * half + 1);
    const cv::Rect band(x - half - max_disparity, y - half - search, 2 * half + 1 + max_disparity, 2 * (half + search) + 1);
    const cv::Rect image(0, 0, left.cols, left.rows);
    if ((patch & image) != patch || (band & image) != band) continue;
    cv::Mat score;
    cv::matchTemplate(right(band), left(patch), score, cv::TM_CCOEFF_NORMED);
    double best = 0;
    cv::Point at;
    cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
    if (best < 0.9 || at.y == 0 || at.y == score.rows - 1) continue;
    // Sub-pixel row from a parabola through the peak and its neighbours above and below.
    const float up = score.at<float>(at.y - 1, at.x), mid = score.at<float>(at.y, at.x), down = score.at<float>(at.y + 1, at.x);
    const double denom = up - 2 * mid + down;
    const double dy = at.y - search + (denom < 0 ? 0.5 * (up - down) / denom : 0.0);
    offsets.push_back(dy);
  }
  return offsets;
}

double MedianAbs(std::vector<double> v) {
  for (double& x : v) x = std::abs(x);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Real EuRoC pairs (V1_01, fisheye-calibrated in Kalibr's camchain): after the rig's Rectify the
// same scene points lie on the same rows; the raw pairs are the control. T_cam0_rect must put cam1's
// centre (from the file's T_cn_cnm1) on the rectified x axis, at the baseline.
TEST(StereoRig, RealEurocPairSharesRowsAfterRectify) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains/voxblox_euroc_camchain.yaml");
  CONFMAP_REQUIRE_REAL_DATA("euroc_v1_01_first40/mav0/cam0/data.csv");
  const StereoCalibration c = LoadStereoCalibration(testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml"));
  const StereoRig rig = StereoRig::From(c);
  ASSERT_TRUE(rig.rectifies());
  EXPECT_NEAR(rig.baseline(), 0.1101, 5e-4);
  const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c.R.val);
  const Eigen::Vector3d T(c.T[0], c.T[1], c.T[2]);
  const Eigen::Vector3d cam1_in_rect = rig.T_cam0_rect().inverse() * Eigen::Vector3d(-R.transpose() * T);
  EXPECT_NEAR(cam1_in_rect.x(), rig.baseline(), 1e-6);
  EXPECT_NEAR(cam1_in_rect.y(), 0, 1e-6);
  EXPECT_NEAR(cam1_in_rect.z(), 0, 1e-6);

  const std::string root = testing::RealDataPath("euroc_v1_01_first40/mav0/");
  const std::vector<std::string> names = testing::EurocImageNames(root + "cam0/");
  ASSERT_GE(names.size(), 3u);
  for (const std::string& name : {names.front(), names[names.size() / 2], names.back()}) {
    SCOPED_TRACE(name);
    const cv::Mat left = cv::imread(root + "cam0/data/" + name, cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(root + "cam1/data/" + name, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty());
    ASSERT_FALSE(right.empty());
    const auto [l, r] = rig.Rectify(left, right);
    const std::vector<double> rectified = RowOffsets(l, r, 8), raw = RowOffsets(left, right, 8);
    std::cout << name << ": median |row offset| raw " << (raw.empty() ? NAN : MedianAbs(raw)) << " px over "
              << raw.size() << " matches, rectified " << (rectified.empty() ? NAN : MedianAbs(rectified)) << " px over "
              << rectified.size() << "\n";
    ASSERT_GE(rectified.size(), 40u);
    ASSERT_GE(raw.size(), 10u);
    EXPECT_LT(MedianAbs(rectified), 0.25);
    EXPECT_GT(MedianAbs(raw), 1.0);
  }
}

}  // namespace
}  // namespace confmap
