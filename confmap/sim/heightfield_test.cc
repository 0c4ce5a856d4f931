#include "confmap/sim/heightfield.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace confmap::sim {
namespace {

Heightfield Bumpy(double cell = 0.1) {
  const int nx = 80, ny = 60;
  std::vector<float> h((nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      h[j * (nx + 1) + i] = static_cast<float>(-2 + 0.3 * std::sin(0.7 * i * cell) * std::cos(1.1 * j * cell) + 0.05 * ((i * 7 + j * 3) % 5));
  return Heightfield(-4, -3, cell, nx, ny, h);
}

TEST(Heightfield, RayHitsLieOnTheSurfaceAtTheirHeight) {
  const Heightfield field = Bumpy();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  int hits = 0;
  for (int k = 0; k < 5000; ++k) {
    const Eigen::Vector3d o(uniform(rng), uniform(rng), 0.5 * uniform(rng));
    const Eigen::Vector3d d(uniform(rng), uniform(rng), -0.05 - std::abs(uniform(rng)));  // down, often grazing
    auto hit = field.Intersect(o, d, 1e-9);
    if (!hit) continue;
    ++hits;
    const Eigen::Vector3d p = o + hit->t * d;
    ASSERT_NEAR(p.z(), field.HeightAt(p.x(), p.y()), 1e-6);
    ASSERT_NEAR(field.SignedDistance(p), 0.0, 1e-6);
    ASSERT_LT(hit->normal.dot(d), 0);
    // Nothing in front of the hit: the ray stays above the surface before it.
    for (double s = 0.05; s < 1; s += 0.05) {
      const Eigen::Vector3d q = o + s * hit->t * d;
      ASSERT_GT(q.z(), field.HeightAt(q.x(), q.y()) - 1e-9);
    }
  }
  EXPECT_GT(hits, 3000);  // the rest leave the grid first
}

TEST(Heightfield, StraightDownAndFromBelow) {
  const Heightfield field = Bumpy();
  auto down = field.Intersect(Eigen::Vector3d(0.33, 0.21, 0), Eigen::Vector3d(0, 0, -1), 0);
  ASSERT_TRUE(down);
  EXPECT_NEAR(-down->t, field.HeightAt(0.33, 0.21), 1e-9);
  auto up = field.Intersect(Eigen::Vector3d(0.33, 0.21, -5), Eigen::Vector3d(0, 0, 1), 0);
  ASSERT_TRUE(up);
  EXPECT_LT(up->normal.z(), 0);  // seen from below, the normal faces down
  EXPECT_FALSE(field.Intersect(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 1), 0));
  EXPECT_FALSE(field.Intersect(Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(0, 0, -1), 0));  // beyond the grid
}

TEST(Heightfield, SignedDistanceOfATiltedPlaneIsThePlaneDistance) {
  // z = 0.2 x + 0.1 y: any triangulation of it is the plane itself.
  const int n = 40;
  const double cell = 0.25;
  std::vector<float> h((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) h[j * (n + 1) + i] = static_cast<float>(0.2 * (i * cell - 5) + 0.1 * (j * cell - 5));
  const Heightfield field(-5, -5, cell, n, n, h);
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.2, -0.1, 1).normalized();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-2, 2);
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p(uniform(rng), uniform(rng), uniform(rng));
    ASSERT_NEAR(field.SignedDistance(p), normal.dot(p), 1e-5) << p.transpose();
  }
}

TEST(Heightfield, TriangulationIsTheRayCastSurface) {
  const Heightfield field = Bumpy(0.2);
  Mesh mesh;
  field.Triangulate(0.1, mesh);
  EXPECT_EQ(mesh.triangles.size(), 2u * 80 * 60);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    ASSERT_GT((b - a).cross(c - a).z(), 0);  // counter-clockwise from above
    const Eigen::Vector3d centre = (a + b + c) / 3;
    ASSERT_NEAR(field.HeightAt(centre.x(), centre.y()), centre.z(), 1e-5);
  }
}

}  // namespace
}  // namespace confmap::sim
