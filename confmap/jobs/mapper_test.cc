// The paper's findings, as tests on the simulated tank: what the map's confidence must show.
#include "confmap/pipeline/mapper.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "confmap/eval/mesh_metrics.h"
#include "confmap/jobs/demo.h"
#include "confmap/sim/visibility.h"
#include "confmap/sim/worlds.h"
#include "confmap/sim/material.h"
#include "confmap/sim/render.h"
#include "confmap/sim/scene.h"
#include "confmap/sim/simulator.h"

namespace confmap {
namespace {

sim::SimulatorOptions SmallTank(int frames, int laps = 1) {
  sim::SimulatorOptions o;
  o.camera.width = 360;
  o.camera.height = 270;
  o.trajectory.laps = laps;
  o.trajectory.frames = frames;
  return o;
}

MapperOptions PaperMapper(WeightUpdate update) {
  MapperOptions o;
  o.stereo.sgbm.num_disparities = 64;  // half resolution: half the disparities
  o.tsdf.weighting = Weighting::kConfidence;
  o.tsdf.weight_update = update;
  o.mesh.min_weight = 1e-4f;
  o.mesh.min_confidence = 0.0f;
  o.threads = 2;
  return o;
}

struct RegionStats {
  std::map<std::string, double> mean;
  std::map<std::string, std::size_t> count;
};

RegionStats ByRegion(const sim::Simulation& sim, const PointCloud& voxels, const std::string& property) {
  RegionStats s;
  MeanByRegion(sim.world.scene, voxels, property, s.mean, s.count);
  return s;
}

// Fuses frames [begin, end) of the simulation into the mapper.
void Fuse(const sim::Simulation& sim, Mapper& mapper, std::size_t begin, std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) {
    const sim::StereoFrame f = sim.Render(k);
    mapper.Integrate(f.left, f.right, sim.poses[k].T_world_cam);
  }
}

TEST(PaperFindings, TextureRichSurfacesEndMoreConfidentThanTheDarkPatch) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(90));
  Mapper mapper(PaperMapper(WeightUpdate::kDecoupled), StereoRig::Rectified(sim.rig.camera, sim.rig.baseline));
  Fuse(sim, mapper, 0, sim.poses.size());
  const PointCloud voxels = mapper.SurfaceVoxels();
  const RegionStats s = ByRegion(sim, voxels, "confidence");
  ASSERT_GT(s.count.count("texture_poor"), 0u) << "the lap never mapped the dark patch";
  ASSERT_GT(s.count.at("texture_poor"), 10u);
  // Margin: 0.05 in confidence (the demo's full-resolution lap shows about 0.12 to 0.18).
  EXPECT_LT(s.mean.at("texture_poor"), s.mean.at("wall") - 0.05);
  EXPECT_LT(s.mean.at("texture_poor"), s.mean.at("floor") - 0.05);
}

// The map's confidence must also say where the map is wrong: ranked by it, the errors of every
// observed surface voxel (its stored distance against the truth's at its centre) sparsify below a
// random ranking's flat curve (not only those the mesh thresholds keep, which the confidence
// already trusts).
TEST(MapperAccuracy, ClassicalMatcherMapsATankLapCloseToTheTruthWithAConfidenceThatRanksItsError) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(90));
  MapperOptions options;  // the Mapper's defaults, at half resolution
  options.stereo.sgbm.num_disparities = 64;
  options.threads = 2;
  Mapper mapper(options, StereoRig::Rectified(sim.rig.camera, sim.rig.baseline));
  const Mesh truth = sim::WorldMesh(sim.world, 0.1);
  sim::VisibilityMarker seen(truth);
  for (std::size_t k = 0; k < sim.poses.size(); ++k) {
    const sim::StereoFrame f = sim.Render(k);
    mapper.Integrate(f.left, f.right, sim.poses[k].T_world_cam);
    seen.Add(f.depth, sim.rig.camera, sim.poses[k].T_world_cam, 6.0);
  }
  const MeshAccuracy acc = EvaluateMesh(mapper.ExtractMesh(), seen.Seen(), 0.05);
  // Half the full resolution doubles stereo's depth noise: measured 10.3 mm at 0.85 completeness
  // (the full-resolution lap: 4.5 mm at 0.945); bounds with margin.
  EXPECT_LT(acc.mean, 0.02) << acc.mean;
  EXPECT_GT(acc.completeness, 0.6) << acc.completeness;

  const PointCloud voxels = ExtractSurfaceVoxels(mapper.tsdf(), MeshOptions());  // every observed voxel
  ASSERT_GT(voxels.points.size(), 10000u);
  const Sparsification s = MapConfidenceQuality(voxels.points, voxels.properties[2].values, voxels.properties[0].values,
                                                MeshDistance(truth, 1.0, 0.1));
  std::printf("half-resolution lap: mean %.1f mm at %.3f completeness; map confidence %.2f of random (oracle %.2f)\n",
              acc.mean * 1e3, acc.completeness, s.auc / s.auc_random, s.auc_optimal / s.auc_random);
  // Scored by each voxel's stored-distance error: measured 0.36 of random (the oracle's 0.20;
  // 0.51 before SGBM matched from both vertical directions); bound 0.6, the bar.
  EXPECT_LT(s.auc, 0.6 * s.auc_random) << s.auc << " (optimal " << s.auc_optimal << ", random " << s.auc_random << ")";
}

// A turbid lap: the voxels the mesh thresholds keep, ranked by the confidence they report, against
// their own error. The tank's walls lie on voxel faces, so a wall voxel's true distance is half a
// voxel and |Φ| alone would rank its error; the same lap on a grid shifted by a quarter voxel
// takes that away, and the ranking must hold there too. Control: the frames' spread alone
// (consistency) ranks far worse on both grids. Measured at this half resolution: 0.65 and 0.67 of
// random against consistency's 0.95 and 0.94 (full resolution, docs/confidence.md: 0.56 and 0.67).
TEST(MapperAccuracy, TurbidTankSurfaceVoxelsRankTheirOwnErrorOnEitherGridPhase) {
  sim::SimulatorOptions tank = SmallTank(90);
  tank.image.turbidity = 0.3;
  const sim::Simulation sim = sim::MakeSimulation(tank);
  const Mesh truth = sim::WorldMesh(sim.world, 0.1);
  const MeshDistance to_truth(truth, 1.0, 0.1);
  for (const double shift : {0.0, 0.0125}) {
    MapperOptions options;  // the Mapper's defaults, at half resolution
    options.stereo.sgbm.num_disparities = 64;
    options.threads = 2;
    options.origin.automatic = false;
    options.origin.x = options.origin.y = options.origin.z = shift;
    Mapper mapper(options, StereoRig::Rectified(sim.rig.camera, sim.rig.baseline));
    Fuse(sim, mapper, 0, sim.poses.size());
    auto share_of_random = [&](VoxelConfidenceMode mode) {
      MeshOptions mesh = options.mesh;
      mesh.voxel_confidence.mode = mode;
      PointCloud voxels = mapper.SurfaceVoxels(mesh);
      EXPECT_GT(voxels.points.size(), 5000u);
      for (Eigen::Vector3f& p : voxels.points) p += voxels.origin.cast<float>();
      const Sparsification s = MapConfidenceQuality(voxels.points, voxels.properties[2].values, voxels.properties[0].values, to_truth);
      return std::array<double, 2>{s.auc / s.auc_random, s.auc_optimal / s.auc_random};
    };
    const auto neighbourhood = share_of_random(VoxelConfidenceMode::kNeighbourhood);
    const auto consistency = share_of_random(VoxelConfidenceMode::kConsistency);
    std::printf("grid shifted by %.4f m: neighbourhood %.3f of random, consistency %.3f (oracle %.3f)\n", shift,
                neighbourhood[0], consistency[0], neighbourhood[1]);
    EXPECT_LT(neighbourhood[0], 0.75) << shift;
    EXPECT_LT(neighbourhood[0], consistency[0] - 0.1) << shift;
  }
}

Transform Rotation(double roll_deg, double yaw_deg) {
  Transform T = Transform::Identity();
  T.linear() = (Eigen::AngleAxisd(roll_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  return T;
}

struct RigMapError {
  double mean = 0, completeness = 0;
};

// The map of 30 frames of a rig whose raw cameras are the simulator's rectified pair rolled by
// `roll_deg` about their optical axes (so the baseline no longer runs along their rows) and turned
// `toe_in_deg` towards each other (no distortion), as calibrated, against
// the truth the lap saw. Each pair goes in raw with the raw cam0 pose; `compose` false undoes the
// Mapper's T_cam0_rect, so the raw pose is taken for the rectified camera's, as a shell that
// forgot the rectifying rotation would have it.
RigMapError RawRigMapError(double roll_deg, double toe_in_deg, bool compose) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(30));
  const Transform T_rect_cam0 = Rotation(roll_deg, toe_in_deg);
  Transform T_rect_cam1 = Rotation(roll_deg, -toe_in_deg);
  T_rect_cam1.translation() = Eigen::Vector3d(sim.rig.baseline, 0, 0);
  const Transform T_cam1_cam0 = T_rect_cam1.inverse() * T_rect_cam0;
  StereoCalibration c;
  const PinholeCamera& cam = sim.rig.camera;
  c.cam0.K = c.cam1.K = cv::Matx33d(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  c.cam0.distortion = c.cam1.distortion = {0, 0, 0, 0, 0};
  c.cam0.size = c.cam1.size = cv::Size(cam.width, cam.height);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c.R(r, k) = T_cam1_cam0.linear()(r, k);
    c.T[r] = T_cam1_cam0.translation()[r];
  }
  c.source = "raw rig";
  MapperOptions options;
  options.stereo.sgbm.num_disparities = 64;
  options.threads = 2;
  Mapper mapper(options, c, cv::Size(cam.width, cam.height));
  EXPECT_EQ(mapper.rig()->rectifies(), roll_deg != 0 || toe_in_deg != 0);
  const Mesh truth = sim::WorldMesh(sim.world, 0.1);
  sim::VisibilityMarker seen(truth);
  Transform T_left_light = Transform::Identity();
  T_left_light.translation() = Eigen::Vector3d(sim.image.light_x, sim.image.light_y, sim.image.light_z);
  for (std::size_t k = 0; k < sim.poses.size(); ++k) {
    const Transform& T_world_rect = sim.poses[k].T_world_cam;
    const Transform T_world_cam0 = T_world_rect * T_rect_cam0;
    const Transform T_world_light = T_world_rect * T_left_light;
    const cv::Mat left = sim::RenderImage(sim.world.scene, cam, T_world_cam0, T_world_light, sim.image, 2 * k + 11);
    const cv::Mat right =
        sim::RenderImage(sim.world.scene, cam, T_world_rect * T_rect_cam1, T_world_light, sim.image, 2 * k + 12);
    mapper.Integrate(left, right, compose ? T_world_cam0 : T_world_cam0 * mapper.rig()->T_cam0_rect().inverse());
    seen.Add(sim::RenderDepth(sim.world.scene, cam, T_world_rect), cam, T_world_rect, 6.0);
  }
  const MeshAccuracy acc = EvaluateMesh(mapper.ExtractMesh(), seen.Seen(), 0.05);
  std::printf("rig rolled %.0f°, toed in %.0f°, %s: mean %.1f mm at %.3f completeness\n", roll_deg, toe_in_deg,
              compose ? "raw cam0 poses" : "T_cam0_rect undone", 1e3 * acc.mean, acc.completeness);
  return {acc.mean, acc.completeness};
}

// A raw rig is rectified by the Mapper, and the raw cam0 poses it is given land the map where the
// truth is, as a rectified rig's do; the control, with T_cam0_rect undone, puts the surfaces off.
TEST(Mapper, RawRigMapsAtTheRawCameraPoses) {
  const RigMapError rectified = RawRigMapError(0, 0, true);
  const RigMapError raw = RawRigMapError(5, 2, true);
  const RigMapError forgotten = RawRigMapError(5, 2, false);
  EXPECT_LT(raw.mean, 1.5 * rectified.mean + 0.002);
  EXPECT_GT(raw.completeness, 0.6 * rectified.completeness);  // the rectified view is cropped (alpha 0)
  EXPECT_TRUE(forgotten.mean > 2 * raw.mean || forgotten.completeness < 0.5 * raw.completeness)
      << forgotten.mean << " m at " << forgotten.completeness;
}

// Mean stereo confidence of the pixels of every third of `frames` frames by ground-truth depth:
// 1–2 m, 2–3 m, 3–5 m.
std::array<double, 3> ConfidenceByDepth(double turbidity, int frames) {
  sim::SimulatorOptions options = SmallTank(frames);
  options.image.turbidity = turbidity;
  const sim::Simulation sim = sim::MakeSimulation(options);
  StereoDepth stereo(PaperMapper(WeightUpdate::kDecoupled).stereo);
  double sum[3] = {0, 0, 0};
  std::size_t n[3] = {0, 0, 0};
  for (std::size_t k = 0; k < sim.poses.size(); k += 3) {
    const sim::StereoFrame f = sim.Render(k);
    const StereoFrame s = stereo.Compute(f.left, f.right, sim.rig.camera.fx, sim.rig.baseline);
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = 0; u < f.depth.cols; ++u) {
        const float z = f.depth.at<float>(v, u), c = s.confidence.at<float>(v, u);
        if (std::isnan(c) || z <= 0) continue;
        const int bin = z < 1 ? -1 : z < 2 ? 0 : z < 3 ? 1 : z < 5 ? 2 : -1;
        if (bin < 0) continue;
        sum[bin] += c;
        ++n[bin];
      }
  }
  for (int b = 0; b < 3; ++b) EXPECT_GT(n[b], 1000u) << "bin " << b;
  return {sum[0] / std::max<std::size_t>(1, n[0]), sum[1] / std::max<std::size_t>(1, n[1]),
          sum[2] / std::max<std::size_t>(1, n[2])};
}

// The onboard light falls off with distance in any water, so the control is clear water: the
// turbid lap's confidence must fall with distance, and fall by more than the clear lap's.
TEST(PaperFindings, InTurbidWaterConfidenceFallsWithDistanceMoreThanInClearWater) {
  const std::array<double, 3> turbid = ConfidenceByDepth(0.3, 30), clear = ConfidenceByDepth(0.0, 30);
  // Margin: each bin at least 0.02 below the nearer one.
  EXPECT_GT(turbid[0], turbid[1] + 0.02) << turbid[0] << " " << turbid[1] << " " << turbid[2];
  EXPECT_GT(turbid[1], turbid[2] + 0.02) << turbid[0] << " " << turbid[1] << " " << turbid[2];
  const double turbid_drop = turbid[0] - turbid[2], clear_drop = clear[0] - clear[2];
  // Measured drops from 1–2 m to 3–5 m: 0.65 turbid (β = 0.3/m), 0.07 clear; margin 0.3.
  EXPECT_GT(turbid_drop, clear_drop + 0.3) << "turbid " << turbid_drop << ", clear " << clear_drop;
}

using VoxelKey = std::pair<BlockIndex, int>;  // block, linear index in it

// Weight of every observed surface voxel (|Φ| < μ/2).
std::map<VoxelKey, float> SurfaceWeights(const TsdfLayer& layer) {
  std::map<VoxelKey, float> out;
  const GridGeometry& g = layer.geometry();
  for (const BlockIndex& index : layer.SortedIndices())
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const TsdfVoxel& v = layer.Find(index)->voxel(i);
      if (v.weight > 1e-4f && std::abs(v.distance) < 0.5f * g.voxel_size()) out[{index, i}] = v.weight;
    }
  return out;
}

// Median over `before`'s voxels of their weight in `layer` now over their weight then.
double MedianWeightRatio(const std::map<VoxelKey, float>& before, const TsdfLayer& layer) {
  std::vector<double> r;
  for (const auto& [key, w] : before) r.push_back(layer.Find(key.first)->voxel(key.second).weight / w);
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}

// The second lap flies the first one's path again. The paper's average rule keeps a voxel's
// confidence where one lap left it; Voxblox's accumulate rule adds the second lap's weights to the
// first's, so a voxel seen as often again ends with twice the weight.
TEST(PaperFindings, AveragedConfidenceIsStableOverRevisitsWhileAccumulatedWeightsDouble) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(120, 2));
  const std::size_t lap = sim.poses.size() / 2;
  double ratio[2];
  int i = 0;
  for (WeightUpdate update : {WeightUpdate::kAverage, WeightUpdate::kAccumulate}) {
    Mapper mapper(PaperMapper(update), StereoRig::Rectified(sim.rig.camera, sim.rig.baseline));
    Fuse(sim, mapper, 0, lap);
    const auto one = SurfaceWeights(mapper.tsdf());
    ASSERT_GT(one.size(), 10000u);
    Fuse(sim, mapper, lap, sim.poses.size());
    ratio[i++] = MedianWeightRatio(one, mapper.tsdf());
  }
  // Measured medians 1.000 and 2.000; a rule that half-counted or double-counted the second lap
  // would miss the tolerances (0.05 and 0.1) by far.
  EXPECT_NEAR(ratio[0], 1.0, 0.05) << "average: " << ratio[0];
  EXPECT_NEAR(ratio[1], 2.0, 0.10) << "accumulate: " << ratio[1];
}

// Mean stereo confidence of floor pixels at 1.3–1.7 m range whose angle between the viewing ray and
// the floor's normal lies in [lo, hi] degrees, over `frames` frames of a lap at `height` metres
// with the camera pitched down by `tilt_deg`.
double FloorConfidence(double height, double tilt_deg, double lo, double hi, std::size_t* pixels) {
  sim::SimulatorOptions options = SmallTank(30);
  options.trajectory.tank.height = height;
  options.trajectory.tank.tilt_deg = tilt_deg;
  const sim::Simulation sim = sim::MakeSimulation(options);
  StereoDepth stereo(PaperMapper(WeightUpdate::kDecoupled).stereo);
  const PinholeCamera& cam = sim.rig.camera;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < sim.poses.size(); k += 3) {
    const sim::StereoFrame f = sim.Render(k);
    const StereoFrame s = stereo.Compute(f.left, f.right, cam.fx, sim.rig.baseline);
    const Eigen::Matrix3d R = sim.poses[k].T_world_cam.linear();
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = 0; u < f.depth.cols; ++u) {
        const float z = f.depth.at<float>(v, u), c = s.confidence.at<float>(v, u);
        if (std::isnan(c) || z <= 0 || f.regions.at<uint8_t>(v, u) != static_cast<uint8_t>(sim::Region::kFloor)) continue;
        const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        const double range = z * ray.norm();
        const double angle = std::acos(std::abs((R * ray.normalized()).z())) * 180.0 / M_PI;  // the floor's normal is z
        if (range < 1.3 || range > 1.7 || angle < lo || angle > hi) continue;
        sum += c;
        ++n;
      }
  }
  *pixels = n;
  return sum / std::max<std::size_t>(1, n);
}

// One material (the tank floor) at one range, seen head-on from 1.3 m up and at a grazing angle
// from 0.45 m up: the grazing view's foreshortened texture and dimmer light make it less trusted.
TEST(PaperFindings, OneSurfaceSeenAtAGrazingAngleIsLessConfidentThanSeenHeadOn) {
  std::size_t head_on_pixels = 0, grazing_pixels = 0;
  const double head_on = FloorConfidence(1.3, 75, 0, 35, &head_on_pixels);
  const double grazing = FloorConfidence(0.45, 16, 65, 80, &grazing_pixels);
  ASSERT_GT(head_on_pixels, 10000u);
  ASSERT_GT(grazing_pixels, 10000u);
  // Measured 0.89 grazing (65–80°) against 0.98 head-on (0–35°); margin 0.04.
  EXPECT_LT(grazing, head_on - 0.04) << grazing << " vs " << head_on;
}

}  // namespace
}  // namespace confmap
