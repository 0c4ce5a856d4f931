#include "confmap/esdf/esdf_query.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "confmap/esdf/esdf_integrator.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

using testing::LookAt;
using testing::OrbitPoses;
using testing::RenderFrame;
using testing::SmallCamera;

constexpr float kVoxel = 0.05f;
constexpr double kRadius = 0.6;

struct Maps {
  TsdfLayer tsdf;
  EsdfLayer esdf;
};

// A sphere seen all round, fused with a confidence of 0.6 on its upper half and 0.9 below.
Maps SphereMaps() {
  TsdfOptions o = testing::AnalyticTsdfOptions(kVoxel, IntegratorKind::kProjective, DistanceModel::kPlane);
  o.weighting = Weighting::kConfidence;
  o.weight_update = WeightUpdate::kAverage;
  o.allocate_free_space = true;
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), kRadius);
  Maps maps{TsdfLayer(GridGeometry(o.voxel_size, o.voxels_per_side)), EsdfLayer(GridGeometry(o.voxel_size, o.voxels_per_side))};
  auto integrator = MakeTsdfIntegrator(o);
  std::vector<Transform> poses = OrbitPoses(Eigen::Vector3d::Zero(), 2.0, 0.0, 8);
  poses.push_back(LookAt(Eigen::Vector3d(0.05, 0.02, 2.0), Eigen::Vector3d::Zero()));
  poses.push_back(LookAt(Eigen::Vector3d(-0.04, 0.03, -2.0), Eigen::Vector3d::Zero()));
  for (const auto& pose : poses) {
    DepthFrame frame = RenderFrame(scene, SmallCamera(), pose);
    frame.confidence = cv::Mat(frame.depth.size(), CV_32F, cv::Scalar(0.0f));
    for (int v = 0; v < frame.depth.rows; ++v)
      for (int u = 0; u < frame.depth.cols; ++u) {
        const float z = frame.depth.at<float>(v, u);
        if (z <= 0) continue;
        const Eigen::Vector3d q = pose * frame.camera.Backproject(u, v, z);
        frame.confidence.at<float>(v, u) = q.z() > 0 ? 0.6f : 0.9f;
      }
    integrator->Integrate(frame, maps.tsdf);
  }
  EsdfOptions eo;
  eo.max_distance = 1.0f;
  EsdfIntegrator(eo).Update(maps.tsdf, maps.esdf);
  return maps;
}

const Maps& Sphere() {
  static const Maps maps = SphereMaps();
  return maps;
}

TEST(EsdfQuery, DistanceAndGradientMatchTheSphereBetweenVoxelCentres) {
  const Maps& m = Sphere();
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 400; ++i) {
    // Directions spread over the sphere (golden spiral), 0.1 to 0.4 m off the surface.
    const double z = 1 - 2 * (i + 0.5) / 400, r = std::sqrt(1 - z * z), phi = i * 2.399963;
    const Eigen::Vector3d dir(r * std::cos(phi), r * std::sin(phi), z);
    points.push_back((dir * (kRadius + 0.1 + 0.3 * ((i * 37) % 100) / 100.0)).cast<float>());
  }
  const std::vector<EsdfSample> samples = QueryEsdf(m.esdf, &m.tsdf, points, 2);
  int observed = 0;
  double worst_distance = 0, worst_angle = 0;
  std::vector<double> angles;  // degrees
  for (std::size_t i = 0; i < points.size(); ++i) {
    const EsdfSample& s = samples[i];
    if (!s.observed) continue;
    ++observed;
    const Eigen::Vector3f away = points[i].normalized();
    worst_distance = std::max(worst_distance, std::abs(s.distance - (points[i].norm() - kRadius)));
    // The gradient points away from the nearest surface and is about unit length.
    const double cosine = s.gradient.normalized().dot(away);
    worst_angle = std::max(worst_angle, std::acos(std::min(1.0, cosine)));
    angles.push_back(std::acos(std::min(1.0, cosine)) * 180 / M_PI);
    EXPECT_NEAR(s.gradient.norm(), 1.0, 0.3) << points[i].transpose();
  }
  EXPECT_GT(observed, 150);
  EXPECT_LT(worst_distance, kVoxel);
  // Where two sites are nearly equidistant the field bends between them; elsewhere it is radial.
  std::sort(angles.begin(), angles.end());
  EXPECT_LT(angles[angles.size() / 2], 6.0);
  EXPECT_LT(angles[angles.size() * 9 / 10], 15.0);
  EXPECT_LT(worst_angle, 35 * M_PI / 180);
}

TEST(EsdfQuery, ConfidenceIsThatOfTheNearestSurface) {
  const Maps& m = Sphere();
  const EsdfSample above = QueryEsdf(m.esdf, &m.tsdf, Eigen::Vector3f(0.05f, 0.1f, 0.95f));
  const EsdfSample below = QueryEsdf(m.esdf, &m.tsdf, Eigen::Vector3f(-0.1f, 0.05f, -0.95f));
  ASSERT_TRUE(above.observed && below.observed);
  // Averaged weights (Ω ← (Ω + C)/2) of a voxel seen k times at C are C·(1 − 2⁻ᵏ): between C/2 and C.
  EXPECT_GE(above.confidence, 0.3f);
  EXPECT_LE(above.confidence, 0.6f);
  EXPECT_GE(below.confidence, 0.45f);
  EXPECT_LE(below.confidence, 0.9f);
  EXPECT_GT(below.confidence, above.confidence);
  EXPECT_TRUE(std::isnan(QueryEsdf(m.esdf, nullptr, Eigen::Vector3f(0.05f, 0.1f, 0.95f)).confidence));
}

TEST(EsdfQuery, UnobservedPointsSaySo) {
  const Maps& m = Sphere();
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(30, 0, 0), Eigen::Vector3f(0.1f, 0.1f, 0.2f)}) {
    const EsdfSample s = QueryEsdf(m.esdf, &m.tsdf, p);
    EXPECT_FALSE(s.observed) << p.transpose();
    EXPECT_TRUE(std::isnan(s.distance));
  }
  // Far from the surface but seen through: observed, at the maximum distance.
  const EsdfSample far = QueryEsdf(m.esdf, &m.tsdf, Eigen::Vector3f(1.85f, 0.02f, 0.02f));
  EXPECT_TRUE(far.observed);
  EXPECT_FLOAT_EQ(far.distance, 1.0f);
  EXPECT_TRUE(std::isnan(far.confidence));
}

TEST(EsdfQuery, CloudHoldsEveryObservedVoxelWithItsDistance) {
  const Maps& m = Sphere();
  const PointCloud cloud = ExtractEsdfCloud(m.esdf);
  ASSERT_EQ(cloud.properties.size(), 1u);
  EXPECT_EQ(cloud.properties[0].name, "distance");
  ASSERT_EQ(cloud.properties[0].values.size(), cloud.points.size());
  std::size_t observed = 0;
  for (const BlockIndex& b : m.esdf.SortedIndices())
    for (const EsdfVoxel& v : *m.esdf.Find(b)) observed += v.observed();
  EXPECT_EQ(cloud.points.size(), observed);
  for (std::size_t i = 0; i < cloud.points.size(); i += 97) {
    const EsdfSample s = QueryEsdf(m.esdf, nullptr, cloud.points[i]);  // at a voxel centre: that voxel
    EXPECT_TRUE(s.observed);
    const EsdfVoxel* v = m.esdf.FindVoxel(m.esdf.geometry().VoxelOf(cloud.points[i]));
    EXPECT_FLOAT_EQ(cloud.properties[0].values[i], v->distance);
  }
}

}  // namespace
}  // namespace confmap
