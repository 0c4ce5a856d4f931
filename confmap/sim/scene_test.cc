#include "confmap/sim/scene.h"

#include <gtest/gtest.h>

#include <random>

#include "confmap/sim/heightfield.h"

namespace confmap::sim {
namespace {

TEST(Scene, SphereRayAndDistanceAgree) {
  Scene scene;
  scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(0, 0, 5), 1.0));
  auto hit = scene.Raycast(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 4.0, 1e-12);
  EXPECT_NEAR(scene.SignedDistance(Eigen::Vector3d(0, 0, 5)), -1.0, 1e-12);
  EXPECT_NEAR(scene.SignedDistance(Eigen::Vector3d(0, 3, 5)), 2.0, 1e-12);
}

TEST(Scene, RoomIsHitFromInsideAndSolidOutside) {
  Box room(Eigen::Vector3d(-2, -2, -1), Eigen::Vector3d(2, 2, 1), /*inside_out=*/true);
  auto hit = room.Intersect(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 2.0, 1e-12);
  EXPECT_NEAR(hit->normal.x(), -1.0, 1e-12);
  EXPECT_NEAR(room.SignedDistance(Eigen::Vector3d(1.5, 0, 0)), 0.5, 1e-12);
  EXPECT_NEAR(room.SignedDistance(Eigen::Vector3d(3, 0, 0)), -1.0, 1e-12);
}

TEST(Scene, RenderedDepthOfAFrontoParallelPlaneIsConstant) {
  Scene scene;
  scene.Add(std::make_shared<Plane>(Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(0, 0, -1)));
  PinholeCamera cam{100, 100, 31.5, 23.5, 64, 48};
  const cv::Mat depth = RenderDepth(scene, cam, Transform::Identity());
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) ASSERT_NEAR(depth.at<float>(v, u), 3.0f, 1e-5f);
}

// Every shape: a ray's hit point lies on the zero level of the shape's signed distance, and the
// reported normal faces the ray.
TEST(Scene, HitPointsOfEveryShapeLieOnTheirZeroLevelSet) {
  std::vector<std::shared_ptr<const Shape>> shapes{
      std::make_shared<Sphere>(Eigen::Vector3d(0.2, -0.1, 4), 1.0),
      std::make_shared<Box>(Eigen::Vector3d(-1, -0.5, 3), Eigen::Vector3d(0.7, 1, 4.5)),
      std::make_shared<Box>(Eigen::Vector3d(-6, -6, -6), Eigen::Vector3d(6, 6, 7), true),
      std::make_shared<Cylinder>(Eigen::Vector3d(0, 0, 4), Eigen::Vector3d(1, 2, 0.5), 0.6, 1.2),
      std::make_shared<Basin>(Eigen::Vector3d(-5, -5, -2), Eigen::Vector3d(5, 5, 1))};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1, 1);
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    int hits = 0;
    for (int k = 0; k < 20000; ++k) {
      const Eigen::Vector3d d(uniform(rng), uniform(rng), uniform(rng));
      auto hit = shapes[s]->Intersect(Eigen::Vector3d::Zero(), d, 1e-9);
      if (!hit) continue;
      ++hits;
      const Eigen::Vector3d p = hit->t * d;
      ASSERT_NEAR(shapes[s]->SignedDistance(p), 0.0, 1e-9) << "shape " << s;
      ASSERT_LT(hit->normal.dot(d), 0) << "shape " << s;
      ASSERT_NEAR(hit->normal.norm(), 1.0, 1e-12);
    }
    EXPECT_GT(hits, 100) << "shape " << s;
  }
}

TEST(Scene, CylinderSideAndCapAreHitWhereTheGeometrySaysAndDistanceIsExact) {
  Cylinder pipe(Eigen::Vector3d(0, 0, 5), Eigen::Vector3d::UnitX(), 0.5, 2.0);  // along x
  auto side = pipe.Intersect(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1), 0);
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->t, 4.5, 1e-12);
  EXPECT_NEAR(side->normal.z(), -1.0, 1e-12);
  auto cap = pipe.Intersect(Eigen::Vector3d(-4, 0.1, 5), Eigen::Vector3d(1, 0, 0), 0);
  ASSERT_TRUE(cap);
  EXPECT_NEAR(cap->t, 2.0, 1e-12);
  EXPECT_NEAR(cap->normal.x(), -1.0, 1e-12);
  EXPECT_FALSE(pipe.Intersect(Eigen::Vector3d(-4, 0.6, 5), Eigen::Vector3d(1, 0, 0), 0));
  EXPECT_NEAR(pipe.SignedDistance(Eigen::Vector3d(0, 0, 5)), -0.5, 1e-12);
  EXPECT_NEAR(pipe.SignedDistance(Eigen::Vector3d(1, 0, 6.5)), 1.0, 1e-12);
  EXPECT_NEAR(pipe.SignedDistance(Eigen::Vector3d(5, 0, 5)), 3.0, 1e-12);
  EXPECT_NEAR(pipe.SignedDistance(Eigen::Vector3d(5, 0, 9.5)), 5.0, 1e-12);  // 3-4-5 from the rim
}

TEST(Scene, BasinIsOpenAtTheTopAndSolidBelowTheFloorAndBehindTheWalls) {
  Basin tank(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 4, 1.5));
  const Eigen::Vector3d inside(2, 2, 1);
  auto floor = tank.Intersect(inside, Eigen::Vector3d(0, 0, -1), 0);
  ASSERT_TRUE(floor);
  EXPECT_NEAR(floor->t, 1.0, 1e-12);
  auto wall = tank.Intersect(inside, Eigen::Vector3d(-1, 0, 0), 0);
  ASSERT_TRUE(wall);
  EXPECT_NEAR(wall->t, 2.0, 1e-12);
  EXPECT_FALSE(tank.Intersect(inside, Eigen::Vector3d(0, 0, 1), 0));       // the water surface is no surface
  EXPECT_FALSE(tank.Intersect(inside, Eigen::Vector3d(-1, 0, 0.4), 0));    // over the wall's top edge
  EXPECT_NEAR(tank.SignedDistance(inside), 1.0, 1e-12);  // the floor is nearer than any wall
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(5, 2, 0.3)), 0.3, 1e-12);
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(5, 2, -0.4)), -0.4, 1e-12);
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(-0.3, 2, 1.0)), -0.3, 1e-12);
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(-0.3, 2, 1.4)), -0.1, 1e-12);  // the air above is free space
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(-0.3, 2, 1.9)), 0.4, 1e-12);
  EXPECT_NEAR(tank.SignedDistance(Eigen::Vector3d(0.3, 2, 1.9)), 0.5, 1e-12);    // 3-4-5 from the rim
}

TEST(Scene, GroundTruthMeshLiesOnTheSurfaceFacesFreeSpaceAndDropsHiddenFaces) {
  Scene scene;
  scene.Add(std::make_shared<Basin>(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(6, 3, 1.5)));
  scene.Add(std::make_shared<Box>(Eigen::Vector3d(1, 1, -0.01), Eigen::Vector3d(2, 2, 0.5)));
  scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(4, 1.5, 0.29), 0.3));
  scene.Add(std::make_shared<Cylinder>(Eigen::Vector3d(3, 2.5, 0.09), Eigen::Vector3d::UnitX(), 0.1, 1.0));
  const Mesh mesh = GroundTruthMesh(scene, 0.1);
  ASSERT_GT(mesh.triangles.size(), 1000u);
  ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  // On the surface, or in the 1 cm an object is sunk into the floor.
  for (const auto& v : mesh.vertices) {
    const double sd = scene.SignedDistance(v.cast<double>());
    ASSERT_TRUE(sd < 1e-5 && sd > -0.0101) << v.transpose() << " at " << sd;
  }
  std::size_t clearly_outward = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    const Eigen::Vector3d centre = (a + b + c) / 3, normal = (b - a).cross(c - a).normalized();
    // Counter-clockwise seen from free space: the distance grows along the normal.
    ASSERT_GT(scene.SignedDistance(centre + 0.003 * normal), scene.SignedDistance(centre - 0.003 * normal));
    if (scene.SignedDistance(centre + 0.003 * normal) > 0.0015) ++clearly_outward;
    // No floor under the box, no box bottom in the floor.
    ASSERT_FALSE(centre.x() > 1.05 && centre.x() < 1.95 && centre.y() > 1.05 && centre.y() < 1.95 && centre.z() < 0.4);
  }
  EXPECT_GT(clearly_outward, 0.98 * mesh.triangles.size());  // all but creases where two shapes meet
}

TEST(Scene, RegionsComeFromMaterialsAndPatches) {
  Scene scene;
  scene.Add(std::make_shared<Basin>(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(6, 3, 1.5)), Material{Region::kWall});
  scene.AddPatch({Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1e-3), Eigen::Vector3d(7, 4, 1e-3)), Eigen::Vector3d::UnitZ(),
                  Material{Region::kFloor}});
  scene.AddPatch({Eigen::AlignedBox3d(Eigen::Vector3d(1, 0, -1e-3), Eigen::Vector3d(2, 1, 1e-3)), Eigen::Vector3d::UnitZ(),
                  Material{Region::kTexturePoor}});
  scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(4, 1.5, 0.5), 0.3));
  const Eigen::Vector3d eye(3, 1.5, 1);
  auto region_along = [&](const Eigen::Vector3d& d) {
    auto hit = scene.Raycast(eye, d);
    return hit ? scene.RegionAt(*hit, eye + hit->t * d) : Region::kNone;
  };
  EXPECT_EQ(region_along({0, 0, -1}), Region::kFloor);
  EXPECT_EQ(region_along({-1.5, -1, -1}), Region::kTexturePoor);
  EXPECT_EQ(region_along({-1, 0, 0}), Region::kWall);
  EXPECT_EQ(region_along({1, 0, -0.5}), Region::kObject);
  EXPECT_EQ(region_along({0, 0, 1}), Region::kNone);
  EXPECT_EQ(scene.RegionNear({1.5, 0.5, 0.03}), Region::kTexturePoor);
  EXPECT_EQ(scene.RegionNear({2.5, 0.5, -0.02}), Region::kFloor);
  EXPECT_EQ(scene.RegionNear({0.04, 1.5, 0.8}), Region::kWall);
  EXPECT_EQ(scene.RegionNear({4, 1.5, 0.83}), Region::kObject);
  EXPECT_EQ(scene.RegionNear({3, 1.5, 1.0}), Region::kNone);  // 0.5 m from every surface
}

}  // namespace
}  // namespace confmap::sim
