#include "confmap/eval/mesh_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "confmap/core/error.h"

namespace confmap {
namespace {

// A unit square in z = 0 made of two triangles.
Mesh Square(float z = 0.0f, float size = 1.0f) {
  Mesh m;
  m.vertices = {{0, 0, z}, {size, 0, z}, {size, size, z}, {0, size, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(MeshDistance, ExactToFacesEdgesAndCorners) {
  const Mesh square = Square();
  const MeshDistance d(square, 2.0, 0.25);
  EXPECT_NEAR(d.Distance({0.5f, 0.5f, 0.3f}), 0.3, 1e-6);             // above the face
  EXPECT_NEAR(d.Distance({1.4f, 0.5f, 0.3f}), std::hypot(0.4, 0.3), 1e-6);  // beside an edge
  EXPECT_NEAR(d.Distance({-0.3f, -0.4f, 0.0f}), 0.5, 1e-6);           // beyond a corner
  EXPECT_NEAR(d.Distance({0.5f, 0.5f, 5.0f}), 2.0, 1e-6);             // clamped at max_distance
}

TEST(MeshEvaluation, OffsetCopyHasThatErrorAndPartialCopyThatCompleteness) {
  const Mesh truth = Square(0.0f, 2.0f);
  const MeshAccuracy shifted = EvaluateMesh(Square(0.01f, 2.0f), truth, 0.02, 0.02);
  EXPECT_NEAR(shifted.mean, 0.01, 1e-5);
  EXPECT_NEAR(shifted.rmse, 0.01, 1e-5);
  EXPECT_NEAR(shifted.completeness, 1.0, 1e-9);
  // A copy covering one quarter of the truth's area.
  const MeshAccuracy quarter = EvaluateMesh(Square(0.0f, 1.0f), truth, 0.02, 0.02);
  EXPECT_NEAR(quarter.mean, 0.0, 1e-6);
  EXPECT_NEAR(quarter.completeness, 0.25, 0.03);
}

TEST(MeshEvaluation, ConfidenceThatTracksErrorBeatsRandom) {
  const Mesh truth = Square(0.0f, 1.0f);
  const MeshDistance d(truth, 1.0, 0.25);
  std::vector<Eigen::Vector3f> points;
  std::vector<float> confidence;
  for (int i = 0; i < 100; ++i) {
    points.emplace_back(0.5f, 0.5f, 0.001f * i);
    confidence.push_back(1.0f - 0.01f * i);  // the farther, the less confident
  }
  const std::vector<float> stored(points.size(), 0.0f);  // each voxel claims to sit on the surface
  const Sparsification s = MapConfidenceQuality(points, stored, confidence, d);
  EXPECT_NEAR(s.auc, s.auc_optimal, 1e-6);
  EXPECT_LT(s.auc, 0.6 * s.auc_random);
}

// A voxel whose stored distance is the truth's at its centre has no error, however far its centre
// lies from the surface: the grid's placement is not the map's error. Control: the same voxels
// claiming to lie on the surface are scored by their centres' distances.
TEST(MeshEvaluation, MapErrorIsTheStoredDistancesErrorNotTheCentresOffset) {
  const Mesh truth = Square(0.0f, 1.0f);
  const MeshDistance d(truth, 1.0, 0.25);
  std::vector<Eigen::Vector3f> centers;
  std::vector<float> exact, on_surface, confidence;
  for (int i = 0; i < 50; ++i) {
    const float offset = 0.0005f * i * (i % 2 ? 1.0f : -1.0f);  // on both sides, up to 2.5 cm
    centers.emplace_back(0.2f + 0.01f * i, 0.5f, offset);
    exact.push_back(offset);
    on_surface.push_back(0.0f);
    confidence.push_back(0.02f * i);
  }
  const Sparsification perfect = MapConfidenceQuality(centers, exact, confidence, d);
  EXPECT_NEAR(perfect.auc_random, 0.0, 1e-6);
  EXPECT_NEAR(perfect.auc, 0.0, 1e-6);
  const Sparsification claimed = MapConfidenceQuality(centers, on_surface, confidence, d);
  EXPECT_GT(claimed.auc_random, 0.01);
  EXPECT_THROW(MapConfidenceQuality(centers, std::vector<float>(3, 0.0f), confidence, d), std::invalid_argument);
}

}  // namespace
}  // namespace confmap

namespace confmap {
namespace {

Mesh Triangle(float size) {
  Mesh m;
  m.vertices = {{0, 0, 0}, {size, 0, 0}, {0, size, 0}};
  m.triangles = {{0, 1, 2}};
  return m;
}

// The evaluation counts its work before doing it: a 1 km triangle (10⁸ grid cells) and a spacing
// of 1 µm (10¹¹ samples) are refused at once, while the same call on a 10 m triangle runs.
TEST(MeshEvaluation, RefusesWorkBeyondItsBoundsBeforeStartingIt) {
  EXPECT_NO_THROW(EvaluateMesh(Triangle(10), Triangle(10), 0.05, 0.02));
  EXPECT_THROW(EvaluateMesh(Triangle(1000), Triangle(1000), 0.05, 0.02), Error);
  EXPECT_THROW(EvaluateMesh(Triangle(1), Triangle(1), 0.05, 1e-6), Error);
  EXPECT_THROW(SampleSurface(Triangle(1), 0.0), Error);
}

}  // namespace
}  // namespace confmap
