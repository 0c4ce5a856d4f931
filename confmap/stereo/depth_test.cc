#include "confmap/stereo/depth.h"

#include <cmath>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

TEST(DisparityToDepth, IsFocalTimesBaselineOverDisparity) {
  const float nan = std::nanf("");
  cv::Mat d = (cv::Mat_<float>(1, 5) << 10.0f, 50.0f, 0.0f, nan, 2.0f);
  DepthOptions options;
  options.z_min = 0.5f;
  options.z_max = 20.0f;
  const cv::Mat z = DisparityToDepth(d, cv::Mat(), 500.0, 0.1, options);
  EXPECT_NEAR(z.at<float>(0, 0), 500.0 * 0.1 / 10.0, 1e-6);
  EXPECT_NEAR(z.at<float>(0, 1), 1.0, 1e-6);
  EXPECT_TRUE(std::isnan(z.at<float>(0, 2)));  // d ≤ 0
  EXPECT_TRUE(std::isnan(z.at<float>(0, 3)));  // invalid
  EXPECT_TRUE(std::isnan(z.at<float>(0, 4)));  // Z = 25 m > z_max
}

TEST(DisparityToDepth, DropsLowAndMissingConfidence) {
  const float nan = std::nanf("");
  cv::Mat d(1, 4, CV_32F, cv::Scalar(10.0f));
  cv::Mat c = (cv::Mat_<float>(1, 4) << 0.9f, 0.5f, 0.49f, nan);
  DepthOptions options;
  options.min_confidence = 0.5f;
  const cv::Mat z = DisparityToDepth(d, c, 100.0, 0.2, options);
  EXPECT_NEAR(z.at<float>(0, 0), 2.0, 1e-6);
  EXPECT_NEAR(z.at<float>(0, 1), 2.0, 1e-6);  // C = C_min is kept
  EXPECT_TRUE(std::isnan(z.at<float>(0, 2)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 3)));
}

TEST(DisparityToDepth, RejectsBadArguments) {
  cv::Mat d(2, 2, CV_32F, cv::Scalar(1.0f));
  EXPECT_THROW(DisparityToDepth(d, cv::Mat(), 0.0, 0.1, {}), Error);
  EXPECT_THROW(DisparityToDepth(d, cv::Mat(3, 2, CV_32F), 100.0, 0.1, {}), Error);
  EXPECT_THROW(DisparityToDepth(cv::Mat(2, 2, CV_8U), cv::Mat(), 100.0, 0.1, {}), Error);
}

TEST(BackProject, PointsCarryPixelAndConfidenceAndReprojectToTheirPixel) {
  PinholeCamera camera{400, 410, 3.5, 2.5, 8, 6};
  cv::Mat z(6, 8, CV_32F, cv::Scalar(std::nanf("")));
  z.at<float>(1, 2) = 2.0f;
  z.at<float>(4, 7) = 3.0f;
  cv::Mat c(6, 8, CV_32F, cv::Scalar(0.25f));
  c.at<float>(4, 7) = 0.75f;
  const auto points = BackProject(z, c, camera);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].u, 2.0f);
  EXPECT_EQ(points[0].v, 1.0f);
  EXPECT_NEAR(points[0].position.z(), 2.0f, 1e-6);
  EXPECT_NEAR(points[0].position.x(), (2 - 3.5) / 400.0 * 2.0, 1e-6);
  EXPECT_NEAR(points[0].position.y(), (1 - 2.5) / 410.0 * 2.0, 1e-6);
  EXPECT_EQ(points[1].confidence, 0.75f);
  const Eigen::Vector2d pixel = camera.Project(points[1].position.cast<double>());
  EXPECT_NEAR(pixel.x(), 7.0, 1e-4);
  EXPECT_NEAR(pixel.y(), 4.0, 1e-4);

  cv::Mat image(6, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  const PointCloud cloud = ToPointCloud(points, image);
  ASSERT_EQ(cloud.colors.size(), 2u);
  EXPECT_EQ(cloud.colors[0][0], 30);  // red from BGR
  ASSERT_EQ(cloud.properties.size(), 3u);
  EXPECT_EQ(cloud.properties[0].name, "confidence");
  EXPECT_EQ(cloud.properties[0].values[1], 0.75f);
}

}  // namespace
}  // namespace confmap
