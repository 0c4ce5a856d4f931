// The paper's findings, as tests on the simulated tank: what the map's confidence must show.
#include "confmap/pipeline/mapper.h"

#include <gtest/gtest.h>

#include <map>

#include "confmap/eval/mesh_metrics.h"
#include "confmap/pipeline/demo.h"
#include "confmap/sim/visibility.h"
#include "confmap/sim/worlds.h"
#include "confmap/sim/material.h"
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
    mapper.Integrate(f.left, f.right, sim.poses[k].T_world_cam, sim.poses[k].stamp_ns * 1e-9);
  }
}

TEST(PaperFindings, TextureRichSurfacesEndMoreConfidentThanTheDarkPatch) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(90));
  Mapper mapper(PaperMapper(WeightUpdate::kDecoupled), sim.rig.camera, sim.rig.baseline);
  Fuse(sim, mapper, 0, sim.poses.size());
  const PointCloud voxels = mapper.SurfaceVoxels();
  const RegionStats s = ByRegion(sim, voxels, "confidence");
  ASSERT_GT(s.count.count("texture_poor"), 0u) << "the lap never mapped the dark patch";
  ASSERT_GT(s.count.at("texture_poor"), 10u);
  // Margin: 0.05 in confidence (the demo's full-resolution lap shows about 0.12 to 0.18).
  EXPECT_LT(s.mean.at("texture_poor"), s.mean.at("wall") - 0.05);
  EXPECT_LT(s.mean.at("texture_poor"), s.mean.at("floor") - 0.05);
}

// One half-resolution lap mapped with the Mapper's defaults, shared by the tests that score it.
struct DefaultLap {
  Mesh truth;         // the whole world's surface
  Mesh seen;          // the part of it the lap's cameras saw within 6 m
  Mesh mesh;          // the map's mesh under the Mapper's mesh thresholds
  PointCloud voxels;  // every observed surface voxel, no thresholds
  MapperFrameStats last;
  double last_matcher_ms = 0, last_features_ms = 0;
};

const DefaultLap& MapDefaultLap() {
  static const DefaultLap lap = [] {
    DefaultLap out;
    const sim::Simulation sim = sim::MakeSimulation(SmallTank(90));
    MapperOptions options;  // the Mapper's defaults, at half resolution
    options.stereo.sgbm.num_disparities = 64;
    options.threads = 2;
    Mapper mapper(options, sim.rig.camera, sim.rig.baseline);
    out.truth = sim::WorldMesh(sim.world, 0.1);
    sim::VisibilityMarker seen(out.truth);
    for (std::size_t k = 0; k < sim.poses.size(); ++k) {
      const sim::StereoFrame f = sim.Render(k);
      out.last = mapper.Integrate(f.left, f.right, sim.poses[k].T_world_cam, sim.poses[k].stamp_ns * 1e-9);
      seen.Add(f.depth, sim.rig.camera, sim.poses[k].T_world_cam, 6.0);
    }
    out.last_matcher_ms = mapper.last_stereo().matcher_ms;
    out.last_features_ms = mapper.last_stereo().features_ms;
    out.seen = seen.Seen();
    out.mesh = mapper.ExtractMesh();
    out.voxels = ExtractSurfaceVoxels(mapper.tsdf(), MeshOptions());
    return out;
  }();
  return lap;
}

TEST(MapperAccuracy, ClassicalMatcherMapsATankLapCloseToTheTruth) {
  const DefaultLap& lap = MapDefaultLap();
  const MeshAccuracy acc = EvaluateMesh(lap.mesh, lap.seen, 0.05);
  // Half the full resolution doubles stereo's depth noise: bounds twice the full-resolution lap's
  // 7 mm mean at 0.91 completeness, with margin.
  EXPECT_LT(acc.mean, 0.02) << acc.mean;
  EXPECT_GT(acc.completeness, 0.6) << acc.completeness;
}

// The map's confidence must say where the map is wrong: ranked by it, the surface voxels' distances
// to the truth sparsify well below a random ranking's flat curve. Scored on every observed voxel,
// as the mesh thresholds would keep only those the confidence already trusts.
TEST(MapperAccuracy, MapConfidenceRanksTheErrorOfEveryObservedSurfaceVoxel) {
  const DefaultLap& lap = MapDefaultLap();
  ASSERT_GT(lap.voxels.points.size(), 10000u);
  const MeshDistance to_truth(lap.truth, 1.0, 0.1);
  const Sparsification s = MapConfidenceQuality(lap.voxels.points, lap.voxels.properties[0].values, to_truth);
  // Measured 0.68 of random (the oracle's 0.61: a voxel centre lies up to μ/2 off the surface by
  // construction, an error no confidence can rank); bound 0.75.
  EXPECT_LT(s.auc, 0.75 * s.auc_random) << s.auc << " (optimal " << s.auc_optimal << ", random " << s.auc_random << ")";
}

// The stage times add up: the matcher's time already holds the features', so the Mapper reports
// it as the stereo time once.
TEST(MapperTiming, StereoTimeCountsTheFeaturesOnce) {
  const DefaultLap& lap = MapDefaultLap();
  EXPECT_GT(lap.last_features_ms, 0.0);
  EXPECT_DOUBLE_EQ(lap.last.stereo_ms, lap.last_matcher_ms);
}

TEST(PaperFindings, InTurbidWaterConfidenceFallsWithDistance) {
  sim::SimulatorOptions options = SmallTank(30);
  options.image.turbidity = 0.3;
  const sim::Simulation sim = sim::MakeSimulation(options);
  StereoDepth stereo(PaperMapper(WeightUpdate::kDecoupled).stereo);
  // Mean stereo confidence of pixels by ground-truth depth: 1–2 m, 2–3 m, 3–5 m.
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
  for (int b = 0; b < 3; ++b) ASSERT_GT(n[b], 1000u) << "bin " << b;
  const double near = sum[0] / n[0], mid = sum[1] / n[1], far = sum[2] / n[2];
  // Margin: each bin at least 0.02 below the nearer one.
  EXPECT_GT(near, mid + 0.02) << near << " " << mid << " " << far;
  EXPECT_GT(mid, far + 0.02) << near << " " << mid << " " << far;
}

TEST(PaperFindings, AveragedConfidenceIsStableOverRevisitsWhileAccumulatedWeightsGrow) {
  const sim::Simulation sim = sim::MakeSimulation(SmallTank(120, 2));
  const std::size_t lap = sim.poses.size() / 2;
  double one[2], two[2];
  int i = 0;
  for (WeightUpdate update : {WeightUpdate::kAverage, WeightUpdate::kAccumulate}) {
    Mapper mapper(PaperMapper(update), sim.rig.camera, sim.rig.baseline);
    auto mean_confidence = [&] {
      const PointCloud v = mapper.SurfaceVoxels();
      double sum = 0;
      for (float c : v.properties[0].values) sum += c;
      return sum / std::max<std::size_t>(1, v.points.size());
    };
    Fuse(sim, mapper, 0, lap);
    one[i] = mean_confidence();
    Fuse(sim, mapper, lap, sim.poses.size());
    two[i] = mean_confidence();
    ++i;
  }
  // The paper's average rule: within 10 % after the second lap.
  EXPECT_NEAR(two[0], one[0], 0.10 * one[0]) << one[0] << " → " << two[0];
  // Voxblox's accumulate rule: reported confidence is the weight, and it grows with the revisit.
  EXPECT_GT(two[1], 1.4 * one[1]) << one[1] << " → " << two[1];
}

TEST(PaperFindings, WallsSeenAtGrazingAnglesEndLessConfidentThanTheFloorSeenHeadOn) {
  sim::SimulatorOptions options = SmallTank(60);
  options.trajectory.tank.tilt_deg = 75;       // looking almost straight down at the floor
  options.trajectory.tank.yaw_offset_deg = 0;  // along the path: the side walls pass at grazing angles
  options.trajectory.tank.wall_distance = 1.0;
  const sim::Simulation sim = sim::MakeSimulation(options);
  Mapper mapper(PaperMapper(WeightUpdate::kDecoupled), sim.rig.camera, sim.rig.baseline);
  Fuse(sim, mapper, 0, sim.poses.size());
  const RegionStats s = ByRegion(sim, mapper.SurfaceVoxels(), "confidence");
  ASSERT_GT(s.count.count("wall") ? s.count.at("wall") : 0u, 100u);
  ASSERT_GT(s.count.count("floor") ? s.count.at("floor") : 0u, 100u);
  // Margin: 0.03 in confidence.
  EXPECT_LT(s.mean.at("wall"), s.mean.at("floor") - 0.03) << s.mean.at("wall") << " vs " << s.mean.at("floor");
}

}  // namespace
}  // namespace confmap
