#include "confmap/sim/depth_sensor.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap::sim {
namespace {

constexpr double kFocalTimesBaseline = 36.0;  // the default rig: 360 px × 0.1 m

struct ErrorStats {
  double rms_inliers = 0;
  double mismatch_share = 0;
  double inlier_confidence = 0, mismatch_confidence = 0;
};

// Errors of the sensor's depth on a flat wall at z, split into the small ones and the mismatches
// (more than 5 % off).
ErrorStats Measure(double z, const DepthSensorOptions& options) {
  const cv::Mat truth(120, 160, CV_32F, cv::Scalar(z));
  const SensorDepth s = SenseDepth(truth, kFocalTimesBaseline, options, 7);
  ErrorStats out;
  int inliers = 0, mismatches = 0;
  for (int i = 0; i < truth.rows * truth.cols; ++i) {
    const double e = s.depth.at<float>(i) - z;
    if (std::abs(e) > 0.05 * z) {
      ++mismatches;
      out.mismatch_confidence += s.confidence.at<float>(i);
    } else {
      ++inliers;
      out.rms_inliers += e * e;
      out.inlier_confidence += s.confidence.at<float>(i);
    }
  }
  out.rms_inliers = std::sqrt(out.rms_inliers / inliers);
  out.inlier_confidence /= inliers;
  out.mismatch_confidence /= std::max(1, mismatches);
  out.mismatch_share = static_cast<double>(mismatches) / (truth.rows * truth.cols);
  return out;
}

// Stereo's error grows as z²: three times as far, nine times the error (the prediction
// z²·σ_d/(f·B)), and the confidence falls with it; the mismatches are the share asked for and
// their confidence is far below the inliers'. Control: with no mismatches asked, none appear.
TEST(DepthSensor, ErrorGrowsAsTheSquareOfDepthAndConfidenceMarksMismatches) {
  DepthSensorOptions options;
  const ErrorStats near = Measure(1.0, options), far = Measure(3.0, options);
  EXPECT_NEAR(near.rms_inliers, 1.0 * options.disparity_noise_px / kFocalTimesBaseline, 0.1 * near.rms_inliers);
  EXPECT_NEAR(far.rms_inliers / near.rms_inliers, 9.0, 1.0);
  EXPECT_GT(near.inlier_confidence, far.inlier_confidence + 0.3);
  EXPECT_NEAR(near.mismatch_share, options.mismatch_share, 0.005);
  EXPECT_LT(near.mismatch_confidence, 0.2 * near.inlier_confidence);
  options.mismatch_share = 0;
  EXPECT_EQ(Measure(1.0, options).mismatch_share, 0.0);
}

// No depth stays no depth, with zero confidence; the same seed gives the same frame.
TEST(DepthSensor, KeepsHolesAndIsDeterministic) {
  cv::Mat truth(10, 10, CV_32F, cv::Scalar(2.0));
  truth.at<float>(3, 4) = 0.0f;
  const DepthSensorOptions options;
  const SensorDepth a = SenseDepth(truth, kFocalTimesBaseline, options, 3), b = SenseDepth(truth, kFocalTimesBaseline, options, 3);
  EXPECT_EQ(a.depth.at<float>(3, 4), 0.0f);
  EXPECT_EQ(a.confidence.at<float>(3, 4), 0.0f);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.depth, SenseDepth(truth, kFocalTimesBaseline, options, 4).depth, cv::NORM_INF), 0.0);
}

TEST(DepthSensor, ValidateNamesTheField) {
  DepthSensorOptions options;
  options.mismatch_share = 1.5;
  try {
    Validate(options, "depth_sensor");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth_sensor.mismatch_share"), std::string::npos) << e.what();
  }
  options = DepthSensorOptions();
  options.confidence_scale = 0;
  EXPECT_THROW(Validate(options, "depth_sensor"), Error);
}

}  // namespace
}  // namespace confmap::sim
