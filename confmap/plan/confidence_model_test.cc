#include "confmap/plan/confidence_model.h"

#include <cmath>
#include <random>

#include "confmap/core/error.h"

#include <gtest/gtest.h>

namespace confmap {
namespace {

PinholeCamera Camera() { return {200, 200, 160, 120, 320, 240}; }

// A stereo confidence unlike the prior's shape, as measured on the simulator's tank: flat up to
// grazing incidence, then falling, and a little lower with range.
float TrueConfidence(float range, float cos_incidence) {
  return std::clamp(0.9f * std::min(1.0f, cos_incidence / 0.3f) - 0.05f * range, 0.0f, 1.0f);
}

// A frame of the plane through (0, 0, distance) turned `tilt_deg` about the camera's y axis:
// its depth with Gaussian noise, and TrueConfidence at each pixel's true range and incidence.
struct PlaneFrame {
  cv::Mat depth, confidence;
  PlaneFrame(float distance, float tilt_deg, float noise_m, uint64_t seed) {
    const PinholeCamera c = Camera();
    const float a = tilt_deg * static_cast<float>(M_PI) / 180.0f;
    const Eigen::Vector3f n(std::sin(a), 0.0f, -std::cos(a));  // towards the camera
    depth = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(NAN));
    confidence = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(NAN));
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, noise_m);
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const Eigen::Vector3f ray = c.Ray(u, v).cast<float>();
        const float along = n.dot(ray);  // the plane: n·p = n·(0, 0, distance)
        if (along > -1e-3f) continue;     // the ray never meets it in front
        const float z = n.z() * distance / along;
        const Eigen::Vector3f p = z * ray;
        depth.at<float>(v, u) = z + noise(rng);
        confidence.at<float>(v, u) = TrueConfidence(p.norm(), std::abs(n.dot(p.normalized())));
      }
  }
};

// The mean |prediction − truth| over the pixels of a noiseless frame of the plane, at their true
// range and incidence.
template <class Predict>
double MeanError(float distance, float tilt_deg, Predict predict) {
  const PlaneFrame exact(distance, tilt_deg, 0.0f, 0);
  double sum = 0;
  int n = 0;
  ForEachSurfacePixel(exact.depth, exact.confidence, Camera(), [&](float range, float cos_incidence, float c) {
    sum += std::abs(predict(range, cos_incidence) - c);
    ++n;
  });
  EXPECT_GT(n, 1000);
  return sum / std::max(n, 1);
}

TEST(StereoConfidenceModel, LearnsTheResponseOfNoisyFramesAndPredictsAnUnseenPlaneBetterThanItsPrior) {
  StereoConfidenceModel model;
  uint64_t seed = 1;
  for (float distance : {1.0f, 1.7f, 2.5f, 3.5f})
    for (float tilt = 0; tilt <= 80; tilt += 10) {
      const PlaneFrame f(distance, tilt, 0.002f, seed++);
      model.Observe(f.depth, f.confidence, Camera());
    }
  EXPECT_GT(model.pixels(), 1e5);
  const double learnt = MeanError(2.2f, 35.0f, [&](float r, float c) { return model.Predict(r, c); });
  const double prior = MeanError(2.2f, 35.0f, [&](float r, float c) { return model.Prior(r, c); });
  std::printf("unseen plane: mean |error| learnt %.3f, prior %.3f\n", learnt, prior);
  EXPECT_LT(learnt, 0.06);
  EXPECT_GT(prior, 3 * learnt);
  // Grazing incidence is learnt to be worse than head-on at the same range, as the truth has it.
  EXPECT_LT(model.Predict(2.0f, 0.1f), model.Predict(2.0f, 0.9f) - 0.3f);
  // Where no frame reached (past 6 m), the prediction is the prior's.
  EXPECT_FLOAT_EQ(model.Predict(6.5f, 0.9f), model.Prior(6.5f, 0.9f));
}

TEST(StereoConfidenceModel, UntaughtItIsThePriorAndAFewPixelsMoveItLittle) {
  StereoConfidenceModel model;
  EXPECT_GT(model.Prior(1.0f, 1.0f), model.Prior(4.0f, 1.0f));
  EXPECT_GT(model.Prior(2.0f, 1.0f), model.Prior(2.0f, 0.5f));
  EXPECT_EQ(model.Prior(7.0f, 1.0f), 0.0f);
  for (float r : {0.5f, 2.0f, 4.5f})
    for (float c : {0.1f, 0.5f, 0.95f}) EXPECT_NEAR(model.Predict(r, c), model.Prior(r, c), 1e-6f);
  // A wall head-on at 1.2 m whose pixels all have confidence 0, where the prior says 0.9: a few
  // pixels move the prediction a little towards 0, many move it most of the way.
  const cv::Mat depth(8, 88, CV_32F, cv::Scalar(1.2f)), confidence(depth.size(), CV_32F, cv::Scalar(0.0f));
  const PinholeCamera narrow{1e5, 1e5, 44, 4, depth.cols, depth.rows};  // nearly parallel rays
  model.Observe(depth, confidence, narrow);
  const double few = model.pixels();
  ASSERT_GT(few, 10);
  ASSERT_LT(few, 50);
  const float prior = model.Prior(1.2f, 1.0f);
  EXPECT_GT(model.Predict(1.2f, 1.0f), 0.8f * prior);
  EXPECT_LT(model.Predict(1.2f, 1.0f), prior);
  for (int k = 0; k < 100; ++k) model.Observe(depth, confidence, narrow);
  EXPECT_LT(model.Predict(1.2f, 1.0f), 0.1f * prior);
  EXPECT_FLOAT_EQ(model.Predict(1.2f, 0.5f), model.Prior(1.2f, 0.5f));  // another incidence: untouched
}

TEST(StereoConfidenceModel, ImagesOfDifferentSizesAreRefusedByName) {
  StereoConfidenceModel model;
  const cv::Mat depth(10, 10, CV_32F, cv::Scalar(1.0f)), confidence(10, 12, CV_32F, cv::Scalar(0.5f));
  try {
    model.Observe(depth, confidence, Camera());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth and confidence"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace confmap
