// `RunDataset` on real recordings: EuRoC MAV V1_01 (raw radtan images, T_BS, body-frame ground
// truth). The truth the maps are held to comes from outside confmap: gravity (the Vicon frame's z
// is up, so the floor must come out level) and a second, independent calibration of the same rig.
#include "confmap/jobs/dataset_run.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <Eigen/Eigenvalues>

#include "confmap/eval/mesh_metrics.h"
#include "confmap/eval/sparsification.h"
#include "confmap/io/ply.h"
#include "tests/support/cli.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

constexpr const char* kEuroc = "euroc_v1_01_first40";

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, pointing up (z ≥ 0)
  double offset = 0;                                  // normal · p = offset
  std::size_t inliers = 0;
};

// The near-horizontal plane (normal within 30° of world z) through the most points within
// `tolerance` (RANSAC with a fixed seed), refined by a least-squares fit to its inliers: the
// floor, where the map is right. The mats leaning on the walls make bigger planes than the floor
// in some views, hence the restriction to candidates that could be a floor at all.
Plane FloorPlane(const std::vector<Eigen::Vector3f>& points, double tolerance) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  Plane best;
  for (int iteration = 0; iteration < 400; ++iteration) {
    const Eigen::Vector3d a = points[pick(rng)].cast<double>(), b = points[pick(rng)].cast<double>(),
                          c = points[pick(rng)].cast<double>();
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (std::abs(n.z()) < std::cos(30.0 * M_PI / 180.0)) continue;
    const double d = n.dot(a);
    std::size_t count = 0;
    for (const auto& p : points) count += std::abs(n.dot(p.cast<double>()) - d) < tolerance;
    if (count > best.inliers) best = {n, d, count};
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : points)
    if (std::abs(best.normal.dot(p.cast<double>()) - best.offset) < tolerance) in.push_back(p.cast<double>());
  for (const auto& p : in) mean += p / static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : in) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  best.normal = eig.eigenvectors().col(0);
  if (best.normal.z() < 0) best.normal = -best.normal;
  best.offset = best.normal.dot(mean);
  return best;
}

double DegreesFromVertical(const Plane& p) { return std::acos(std::min(1.0, std::abs(p.normal.z()))) * 180.0 / M_PI; }

RunOptions EurocRun() {
  RunOptions o;
  o.dataset = testing::RealDataPath(kEuroc);
  o.max_frames = 8;
  o.frame_step = 5;
  o.render_width = 256;
  o.mapper.threads = 2;
  return o;
}

// The mesh a run writes: its vertices lie on the interpolated zero crossing. The floor is fitted
// to them rather than to the surface voxels (|Φ| < μ/2), whose count on a plane halves when the
// plane moves a few millimetres towards the midpoint between two voxel layers.
std::vector<Eigen::Vector3f> MeshVertices(const std::string& out_dir) {
  return ReadPlyMesh(out_dir + "/mesh.ply").vertices;
}

// The EuRoC sensor.yaml path: raw radtan images rectified, poses composed through T_BS and the
// rectifying rotation. The camera looks at the floor of the Vicon room from about a metre up;
// the largest plane of the map must be that floor, level to a few degrees.
TEST(EurocRealData, MapsTheViconRoomWithALevelFloor) {
  CONFMAP_REQUIRE_REAL_DATA(kEuroc);
  PointCloud voxels;
  const std::string out = testing::FreshTempDir("euroc_run");
  const nlohmann::json m = RunDataset(EurocRun(), out, &voxels);
  EXPECT_EQ(m.at("frames").get<int>(), 8);
  EXPECT_GT(m.at("map").at("blocks").get<int>(), 20);
  EXPECT_GT(m.at("map").at("mesh_triangles").get<int>(), 5000);
  EXPECT_GT(voxels.points.size(), 1000u);
  const std::vector<Eigen::Vector3f> vertices = MeshVertices(out);
  ASSERT_GT(vertices.size(), 3000u);
  const Plane floor = FloorPlane(vertices, 0.03);
  std::printf("floor: %zu of %zu mesh vertices, %.2f° from level, at z = %.3f m\n", floor.inliers,
              vertices.size(), DegreesFromVertical(floor), floor.offset / floor.normal.z());
  EXPECT_GT(floor.inliers, vertices.size() / 5);
  // The camera is 0.92 m above the Vicon origin, looking 22° down (docs/frames.md); the floor it
  // sees is the origin's plane.
  EXPECT_NEAR(floor.offset / floor.normal.z(), 0.0, 0.08);
  EXPECT_LT(DegreesFromVertical(floor), 4.0);
}

// The reported confidence on real frames, which have no ground truth: an independent
// reconstruction stands in for it, OpenCV's SGBM (the quality preset) fused by plain averaging
// (constant weights, accumulated). Surface voxels far from it must report low confidence, and the
// default (neighbourhood) confidence must rank the distance to it better than the pixel mean alone
// (control). Measured over every observed surface voxel of the 40 frames: 0.39 of random against
// the pixel mean's 0.40 and consistency's 0.39 (the oracle 0.23).
TEST(EurocRealData, SurfaceVoxelsFarFromAnIndependentReconstructionReportLowConfidence) {
  CONFMAP_REQUIRE_REAL_DATA(kEuroc);
  RunOptions reference = EurocRun();
  reference.max_frames = 0;
  reference.frame_step = 1;
  ApplyPreset(Preset::kQuality, reference.mapper);
  reference.mapper.tsdf.weighting = Weighting::kConstant;
  reference.mapper.tsdf.weight_update = WeightUpdate::kAccumulate;
  const std::string ref_out = testing::FreshTempDir("euroc_reference");
  RunDataset(reference, ref_out);
  const Mesh reference_mesh = ReadPlyMesh(ref_out + "/mesh.ply");
  ASSERT_GT(reference_mesh.triangles.size(), 1000u);

  auto voxels_of = [&](VoxelConfidenceMode mode) {
    RunOptions run = EurocRun();
    run.max_frames = 0;
    run.frame_step = 1;
    run.mapper.mesh.min_weight = 1e-4f;
    run.mapper.mesh.min_confidence = 0.0f;
    run.mapper.mesh.voxel_confidence.mode = mode;
    PointCloud voxels;
    RunDataset(run, testing::FreshTempDir("euroc_voxels"), &voxels);
    return voxels;
  };
  const PointCloud reported = voxels_of(VoxelConfidenceOptions{}.mode);
  const PointCloud consistency = voxels_of(VoxelConfidenceMode::kConsistency);
  const PointCloud pixel_mean = voxels_of(VoxelConfidenceMode::kPixelMean);
  ASSERT_EQ(reported.points.size(), pixel_mean.points.size());
  ASSERT_EQ(consistency.points.size(), pixel_mean.points.size());
  const MeshDistance to_reference(reference_mesh, 1.0);
  std::vector<float> error, c_reported, c_consistency, c_pixel;
  double near_sum = 0, far_sum = 0;
  int near = 0, far = 0;
  for (std::size_t i = 0; i < reported.points.size(); ++i) {
    const double d = to_reference.Distance(reported.points[i]);
    if (!std::isfinite(d)) continue;
    error.push_back(static_cast<float>(d));
    c_reported.push_back(reported.properties[0].values[i]);
    c_consistency.push_back(consistency.properties[0].values[i]);
    c_pixel.push_back(pixel_mean.properties[0].values[i]);
    if (d < 0.025) near_sum += c_reported.back(), ++near;
    if (d > 0.10) far_sum += c_reported.back(), ++far;
  }
  ASSERT_GT(error.size(), 1000u);
  ASSERT_GT(far, 20);
  const Sparsification a = ComputeSparsification(error, c_reported), b = ComputeSparsification(error, c_pixel);
  const Sparsification c = ComputeSparsification(error, c_consistency);
  std::printf("%zu voxels: reported %.3f of random, consistency %.3f, pixel mean %.3f, oracle %.3f; mean confidence "
              "%.3f within 2.5 cm of the reference (%d), %.3f beyond 10 cm (%d)\n",
              error.size(), a.auc / a.auc_random, c.auc / c.auc_random, b.auc / b.auc_random,
              a.auc_optimal / a.auc_random, near_sum / near, near, far_sum / far, far);
  EXPECT_LT(a.auc / a.auc_random, 0.72);
  EXPECT_LT(a.auc, b.auc);
  EXPECT_LT(far_sum / far, 0.8 * near_sum / near);
}

// The census mode on the same real frames: its map's floor must be the Vicon room's too, level
// and at the origin's height, and within a few centimetres of where the default matcher puts it.
TEST(EurocRealData, CensusModeMapsTheSameLevelFloor) {
  CONFMAP_REQUIRE_REAL_DATA(kEuroc);
  const std::string sgbm_out = testing::FreshTempDir("euroc_sgbm"), census_out = testing::FreshTempDir("euroc_census");
  RunDataset(EurocRun(), sgbm_out);
  RunOptions census = EurocRun();
  census.mapper.stereo.sgbm.mode = SgbmMode::kCensus;
  const nlohmann::json m = RunDataset(census, census_out);
  EXPECT_GT(m.at("map").at("mesh_triangles").get<int>(), 5000);
  const std::vector<Eigen::Vector3f> sgbm_vertices = MeshVertices(sgbm_out), census_vertices = MeshVertices(census_out);
  ASSERT_GT(census_vertices.size(), 3000u);
  const Plane a = FloorPlane(sgbm_vertices, 0.03), b = FloorPlane(census_vertices, 0.03);
  const double za = a.offset / a.normal.z(), zb = b.offset / b.normal.z();
  std::printf("floor at z = %.3f m (3way) and %.3f m (census), %.2f° and %.2f° from level; %zu of %zu census vertices\n",
              za, zb, DegreesFromVertical(a), DegreesFromVertical(b), b.inliers, census_vertices.size());
  EXPECT_GT(b.inliers, census_vertices.size() / 5);
  EXPECT_NEAR(zb, 0.0, 0.08);
  EXPECT_LT(DegreesFromVertical(b), 4.0);
  EXPECT_NEAR(za, zb, 0.03);
}

// Two calibrations of the same rig — EuRoC's radtan sensor.yaml and Kalibr's equidistant camchain
// (a separate calibration) — must put the floor at the same height. Control: the camchain with
// T_cam_imu replaced by the identity (the body-to-camera rotation dropped) tilts the floor.
TEST(EurocRealData, KalibrCamchainAgreesWithSensorYaml) {
  CONFMAP_REQUIRE_REAL_DATA(kEuroc);
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains/voxblox_euroc_camchain.yaml");
  const std::string yaml_out = testing::FreshTempDir("euroc_yaml"), kalibr_out = testing::FreshTempDir("euroc_kalibr");
  RunDataset(EurocRun(), yaml_out);
  RunOptions kalibr = EurocRun();
  kalibr.calib = testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml");
  RunDataset(kalibr, kalibr_out);
  const std::vector<Eigen::Vector3f> yaml_vertices = MeshVertices(yaml_out), kalibr_vertices = MeshVertices(kalibr_out);
  const Plane a = FloorPlane(yaml_vertices, 0.03), b = FloorPlane(kalibr_vertices, 0.03);
  const double za = a.offset / a.normal.z(), zb = b.offset / b.normal.z();
  std::printf("floor at z = %.3f m (sensor.yaml) and %.3f m (Kalibr), %.2f° and %.2f° from level\n", za, zb,
              DegreesFromVertical(a), DegreesFromVertical(b));
  EXPECT_LT(DegreesFromVertical(b), 4.0);
  EXPECT_NEAR(za, zb, 0.05);

  // Control: the same camchain without its camera-to-IMU rotation.
  const std::string dir = testing::FreshTempDir("euroc_wrong");
  std::ifstream in(kalibr.calib);
  std::ofstream out(dir + "/camchain.yaml");
  std::string line;
  int row = -1;
  while (std::getline(in, line)) {
    if (line.find("T_cam_imu:") != std::string::npos) {
      row = 0;
      out << line << "\n";
      continue;
    }
    if (row >= 0 && row < 4) {
      out << "  - [" << (row == 0 ? "1, 0, 0, 0" : row == 1 ? "0, 1, 0, 0" : row == 2 ? "0, 0, 1, 0" : "0, 0, 0, 1")
          << "]\n";
      ++row;
      continue;
    }
    row = -1;
    out << line << "\n";
  }
  out.close();
  RunOptions wrong = kalibr;
  wrong.calib = dir + "/camchain.yaml";
  RunDataset(wrong, dir + "/out");
  const std::vector<Eigen::Vector3f> wrong_vertices = MeshVertices(dir + "/out");
  const Plane c = FloorPlane(wrong_vertices, 0.03);
  const double share = double(b.inliers) / kalibr_vertices.size(), wrong_share = double(c.inliers) / wrong_vertices.size();
  std::printf("floor share %.3f; control without T_cam_imu: best level plane holds %.3f, %.2f° from level\n", share,
              wrong_share, DegreesFromVertical(c));
  EXPECT_GT(share, 0.15);
  EXPECT_LT(wrong_share, share / 2);
}

}  // namespace
}  // namespace confmap
