// The Mapper's depth entry point: depth from any source goes through the same facade, with the
// same effective options, as stereo does.
#include "confmap/pipeline/mapper.h"

#include <gtest/gtest.h>

#include "confmap/core/error.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

// Depth frames of a sphere fused through the Mapper give exactly the map the integrator alone
// builds from them, and the mesh lies on the sphere.
TEST(MapperDepth, IntegrateDepthBuildsTheIntegratorsMapOnTheAnalyticSphere) {
  const double radius = 0.8;
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), radius);
  const PinholeCamera camera = testing::SmallCamera();
  MapperOptions options;
  options.tsdf = TsdfOptions();
  options.tsdf.threads = 1;
  options.mesh = MeshOptions();
  Mapper mapper(options, camera);
  TsdfLayer reference(GridGeometry(options.tsdf.voxel_size, options.tsdf.voxels_per_side));
  const auto integrator = MakeTsdfIntegrator(options.tsdf);
  for (const Transform& T : testing::SpherePoses()) {
    const DepthFrame frame = testing::RenderFrame(scene, camera, T);
    EXPECT_GT(mapper.IntegrateDepth(frame, T).voxels_updated, 0u);
    integrator->Integrate(frame, reference);
    mapper.UpdateMesh();  // the live mesh, changed blocks only
  }
  ASSERT_EQ(mapper.tsdf().size(), reference.size());
  const Mesh a = mapper.ExtractMesh(), b = ExtractMesh(reference, options.mesh);
  const Mesh live = mapper.mesh();
  ASSERT_EQ(live.vertices.size(), b.vertices.size());
  for (std::size_t i = 0; i < live.vertices.size(); ++i) ASSERT_EQ(live.vertices[i], b.vertices[i]);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_GT(a.vertices.size(), 1000u);
  double worst = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i], b.vertices[i]);
    worst = std::max(worst, std::abs(a.vertices[i].cast<double>().norm() - radius));
  }
  EXPECT_LT(worst, options.tsdf.voxel_size);  // on the sphere to within a voxel
}

TEST(MapperDepth, ADepthMapperRefusesStereoAndTheEsdfRuleApplies) {
  MapperOptions options;
  options.esdf.enabled = true;
  Mapper mapper(options, testing::SmallCamera());
  EXPECT_TRUE(mapper.options().tsdf.allocate_free_space);  // the ESDF needs the free space
  const cv::Mat image(120, 160, CV_8U, cv::Scalar(0));
  try {
    mapper.Integrate(image, image, Transform::Identity());
    ADD_FAILURE() << "a depth mapper matched stereo";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("use IntegrateDepth"), std::string::npos) << e.what();
  }
}

// mapper.threads sets every stage's; a negative one is named as the Mapper's option, not as the
// first stage that would have refused it. Control: 1 thread is taken.
TEST(MapperDepth, NegativeThreadsAreNamedAsTheMappersOption) {
  MapperOptions options;
  options.threads = -1;
  try {
    Mapper mapper(options, testing::SmallCamera());
    ADD_FAILURE() << "threads -1 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "mapper.threads: expected 0 (all cores) or more, got -1");
  }
  options.threads = 1;
  EXPECT_EQ(Mapper(options, testing::SmallCamera()).options().tsdf.threads, 1);
}

// One absurd first pose (a fault of its source, 1e12 m out) is refused and does not fix the
// automatic origin, so the frames after it map where they are; a frame that fails leaves the map
// as it was. Control: a first camera 5 km out, a real survey's, fixes the origin there.
TEST(MapperDepth, AnAbsurdFirstPoseIsRefusedWithoutFixingTheOrigin) {
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), 0.8);
  const PinholeCamera camera = testing::SmallCamera();
  MapperOptions options;
  options.tsdf.threads = 1;
  Mapper mapper(options, camera);
  const Transform T = testing::SpherePoses().front();
  const DepthFrame frame = testing::RenderFrame(scene, camera, T);
  Transform absurd = T;
  absurd.translation().x() = 1e12;
  try {
    mapper.IntegrateDepth(frame, absurd);
    ADD_FAILURE() << "a camera 1e12 m out was fused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("T_world_cam: the first camera lies at (1000000000000, "), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(mapper.tsdf().size(), 0u);
  EXPECT_GT(mapper.IntegrateDepth(frame, T).voxels_updated, 0u);
  EXPECT_EQ(mapper.origin(), MapOrigin());

  Mapper surveying(options, camera);
  Transform far = T;
  far.translation().x() += 5000;
  EXPECT_GT(surveying.IntegrateDepth(frame, far).voxels_updated, 0u);
  EXPECT_NEAR(surveying.origin().x, far.translation().x(), options.tsdf.voxel_size * options.tsdf.voxels_per_side);
}

}  // namespace
}  // namespace confmap
