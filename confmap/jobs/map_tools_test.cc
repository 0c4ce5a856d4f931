// Saved maps: a run interrupted mid-sequence and resumed from its checkpoint ends with the map of
// the uninterrupted run, two halves of a sequence merged give the map of all of it, and a saved
// map re-meshes and describes itself without the images.
#include "confmap/jobs/map_tools.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "confmap/core/error.h"
#include "confmap/eval/mesh_metrics.h"
#include "confmap/io/map_file.h"
#include "confmap/io/ply.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/sim/simulator.h"
#include "confmap/sim/worlds.h"
#include "tests/support/cli.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

bool BitIdentical(const TsdfLayer& a, const TsdfLayer& b) {
  if (a.SortedIndices() != b.SortedIndices()) return false;
  for (const BlockIndex& index : a.SortedIndices())
    for (int i = 0; i < a.geometry().voxels_per_block(); ++i) {
      const TsdfVoxel &x = a.Find(index)->voxel(i), &y = b.Find(index)->voxel(i);
      if (std::memcmp(&x, &y, sizeof(TsdfVoxel)) != 0) return false;  // 20 bytes, no padding
    }
  return true;
}

// The simulator's lap as a StereoSequence; reading frame `crash_at` throws, as a dive that ends
// in a power cut.
StereoSequence SimulatedSequence(const sim::Simulation& sim, std::size_t crash_at = SIZE_MAX) {
  StereoSequence s;
  const PinholeCamera& c = sim.rig.camera;
  s.calibration.cam0.K = s.calibration.cam1.K = cv::Matx33d(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  s.calibration.T = cv::Vec3d(-sim.rig.baseline, 0, 0);
  s.calibration.source = "simulator";
  s.size = cv::Size(c.width, c.height);
  for (const auto& pose : sim.poses) {
    s.T_world_cam0.push_back(pose.T_world_cam);
    s.times.push_back(pose.stamp_ns * 1e-9);
  }
  s.read = [&sim, crash_at](std::size_t i, cv::Mat& left, cv::Mat& right) {
    if (i == crash_at) Fail("power cut at frame {}", i);
    const sim::StereoFrame frame = sim.Render(i);
    left = frame.left;
    right = frame.right;
  };
  return s;
}

// The simulated tank lap in `frames` frames of 320×240.
sim::Simulation QuarterSizeLap(int frames) {
  sim::SimulatorOptions so;
  so.camera.width = 320;
  so.camera.height = 240;
  so.trajectory.frames = frames;
  return sim::MakeSimulation(so);
}

RunOptions SmallRun() {
  RunOptions o;
  o.render_width = 256;
  o.mapper.threads = 2;
  return o;
}

TEST(MapTools, ARunResumedFromItsLastCheckpointEndsWithTheUninterruptedMap) {
  const sim::Simulation sim = QuarterSizeLap(10);
  const std::string dir = testing::FreshTempDir("resume");
  const RunOptions o = SmallRun();

  RunOptions whole = o;
  whole.save_map = dir + "/whole.cmap";
  MapSequence(SimulatedSequence(sim), whole, dir + "/whole");

  RunOptions crashing = o;
  crashing.save_map = dir + "/dive.cmap";
  crashing.checkpoint_every = 2;
  EXPECT_THROW(MapSequence(SimulatedSequence(sim, 5), crashing, dir + "/crashed"), Error);
  const LoadedMap checkpoint = LoadMap(dir + "/dive.cmap");
  EXPECT_EQ(checkpoint.info.frames, 4) << "the checkpoint after frames 2 and 4; frame 5 never came";
  EXPECT_DOUBLE_EQ(checkpoint.info.last_time, sim.poses[3].stamp_ns * 1e-9);

  RunOptions resumed = o;
  resumed.resume = dir + "/dive.cmap";
  resumed.save_map = dir + "/resumed.cmap";
  const nlohmann::json m = MapSequence(SimulatedSequence(sim), resumed, dir + "/resumed");
  EXPECT_EQ(m["frames"], 6);
  EXPECT_EQ(m["resumed"]["frames_skipped"], 4);
  const LoadedMap a = LoadMap(dir + "/whole.cmap"), b = LoadMap(dir + "/resumed.cmap");
  EXPECT_EQ(b.info.frames, 10);
  ASSERT_GT(a.tsdf.size(), 100u);
  EXPECT_TRUE(BitIdentical(a.tsdf, b.tsdf)) << "the resumed map differs from the uninterrupted one";
  // Control: the checkpoint alone is not that map.
  EXPECT_FALSE(BitIdentical(a.tsdf, checkpoint.tsdf));

  // A resume with no frame left (a kill after the final checkpoint) keeps the map as it is, its
  // last stamp included, so resuming it once more fuses nothing either.
  RunOptions finished = o;
  finished.resume = dir + "/resumed.cmap";
  finished.save_map = dir + "/resumed.cmap";
  for (int round = 0; round < 2; ++round) {
    EXPECT_EQ(MapSequence(SimulatedSequence(sim), finished, dir + "/finished")["frames"], 0) << round;
    const LoadedMap again = LoadMap(dir + "/resumed.cmap");
    EXPECT_EQ(again.info.frames, 10) << round;
    EXPECT_DOUBLE_EQ(again.info.last_time, b.info.last_time) << round;
    EXPECT_TRUE(BitIdentical(a.tsdf, again.tsdf)) << round;
  }

  // Re-meshing the saved map needs no images and gives the run's mesh.
  MeshMapOptions mesh;
  mesh.map = dir + "/whole.cmap";
  mesh.render_width = 256;
  const nlohmann::json remeshed = MeshMap(mesh, dir + "/remesh");
  const nlohmann::json run = nlohmann::json::parse(testing::ReadFile(dir + "/whole/metrics.json"));
  EXPECT_EQ(remeshed["mesh_triangles"], run["map"]["mesh_triangles"]);
  EXPECT_EQ(remeshed["surface_voxels"], run["map"]["surface_voxels"]);
  mesh.mesh.min_confidence = 0.9f;  // other thresholds: fewer triangles
  EXPECT_LT(MeshMap(mesh, dir + "/remesh_strict")["mesh_triangles"].get<int>(), remeshed["mesh_triangles"].get<int>());

  const nlohmann::json info = MapInfo(dir + "/whole.cmap");
  EXPECT_EQ(info["tsdf_blocks"], a.tsdf.size());
  EXPECT_EQ(info["frames"], 10);
  std::size_t counted = 0;
  for (const auto& n : info["confidence_histogram"]["counts"]) counted += n.get<std::size_t>();
  EXPECT_EQ(counted, info["observed_voxels"].get<std::size_t>());
  // The spread and observation histograms count the same voxels: this map kept its statistics.
  EXPECT_EQ(info["format_version"], kMapFormatVersion);
  EXPECT_EQ(info["voxels_without_statistics"], 0);
  for (const char* key : {"distance_std_histogram", "observations_histogram"}) {
    std::size_t n = 0;
    for (const auto& c : info[key]["counts"]) n += c.get<std::size_t>();
    EXPECT_EQ(n, counted) << key;
  }
  // Ten frames spread over a whole lap barely overlap; none can have seen a voxel 17 times.
  EXPECT_EQ(info["observations_histogram"]["counts"][5], 0);
  EXPECT_EQ(info["options"]["tsdf"]["weighting"], "confidence_inverse_square");
  EXPECT_LT(info["extent_m"]["min"][2].get<double>(), 0.1) << "the tank floor is at z = 0";

  // A run whose grid differs from the map's is refused by name.
  RunOptions other = o;
  other.resume = dir + "/dive.cmap";
  other.mapper.tsdf.voxel_size = 0.04f;
  try {
    MapSequence(SimulatedSequence(sim), other, dir + "/other");
    ADD_FAILURE() << "resumed onto another grid";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dive.cmap: voxel size 0.05 m"), std::string::npos) << e.what();
  }
}

TsdfLayer FuseSphere(const std::vector<Transform>& poses, const TsdfOptions& o) {
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  const auto integrator = MakeTsdfIntegrator(o);
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), 0.6);
  for (const Transform& pose : poses) integrator->Integrate(testing::RenderFrame(scene, testing::SmallCamera(), pose), layer);
  return layer;
}

// Frames in flight: stereo for the next frames runs on worker threads while one is fused, yet the
// map is bit-identical to one frame at a time. A read that fails mid-sequence still fails the
// run only after the frames before it and their checkpoints. Control: the first frames alone
// make another map.
TEST(MapTools, FramesInFlightMapExactlyLikeOneFrameAtATime) {
  const sim::Simulation sim = QuarterSizeLap(6);
  const std::string dir = testing::FreshTempDir("in_flight");
  RunOptions serial = SmallRun(), overlapped = SmallRun(), crashing = SmallRun();
  serial.frames_in_flight = 1;
  serial.save_map = dir + "/serial.cmap";
  overlapped.frames_in_flight = 3;
  overlapped.save_map = dir + "/overlapped.cmap";
  const nlohmann::json a = MapSequence(SimulatedSequence(sim), serial, dir + "/serial");
  const nlohmann::json b = MapSequence(SimulatedSequence(sim), overlapped, dir + "/overlapped");
  EXPECT_EQ(a["frames"], 6);
  EXPECT_EQ(b["frames"], 6);
  EXPECT_EQ(a["filtering"], b["filtering"]);
  EXPECT_EQ(a["map"], b["map"]);
  const LoadedMap x = LoadMap(dir + "/serial.cmap"), y = LoadMap(dir + "/overlapped.cmap");
  ASSERT_GT(x.tsdf.size(), 50u);
  EXPECT_TRUE(BitIdentical(x.tsdf, y.tsdf)) << "frames in flight changed the map";

  crashing.frames_in_flight = 3;
  crashing.save_map = dir + "/crash.cmap";
  crashing.checkpoint_every = 1;
  EXPECT_THROW(MapSequence(SimulatedSequence(sim, 4), crashing, dir + "/crashed"), Error);
  const LoadedMap checkpoint = LoadMap(dir + "/crash.cmap");
  EXPECT_EQ(checkpoint.info.frames, 4) << "frames 0-3 come before the failed read, and each was checkpointed";
  EXPECT_FALSE(BitIdentical(x.tsdf, checkpoint.tsdf));
}

TEST(MapTools, ASurveyThirtyKilometresOutMapsSavesAndReMeshesAsAtTheWorldOrigin) {
  // UTM-like navigation: the same lap with every pose (and the truth) moved 30 km out, by whole
  // voxels but no whole number of blocks. The map takes an origin from the first camera, keeps its
  // float voxels near it, and must score as the lap at the world origin does (the same voxels).
  const sim::Simulation sim = QuarterSizeLap(6);
  const std::string dir = testing::FreshTempDir("far_origin");
  const Eigen::Vector3d far(30017.35, -20003.90, 41.25);
  Mesh truth = sim::WorldMesh(sim.world);
  WritePly(dir + "/truth.ply", truth);
  truth.origin = far;  // the same vertices, stated 30 km out
  WritePly(dir + "/truth_far.ply", truth);
  StereoSequence near_lap = SimulatedSequence(sim), far_lap = SimulatedSequence(sim);
  near_lap.ground_truth_mesh = dir + "/truth.ply";
  far_lap.ground_truth_mesh = dir + "/truth_far.ply";
  for (Transform& T : far_lap.T_world_cam0) T.translation() += far;

  RunOptions o = SmallRun();
  const nlohmann::json at_zero = MapSequence(near_lap, o, dir + "/near");
  o.save_map = dir + "/far.cmap";
  const nlohmann::json out_there = MapSequence(far_lap, o, dir + "/far");
  const Eigen::Vector3d origin(out_there["map_origin"][0], out_there["map_origin"][1], out_there["map_origin"][2]);
  EXPECT_LE((origin - far_lap.T_world_cam0[0].translation()).cwiseAbs().maxCoeff(), 0.4)
      << "the first camera's position, to whole 0.8 m blocks";
  EXPECT_EQ(at_zero["map_origin"], nlohmann::json({0.0, 0.0, 0.0}));
  EXPECT_NEAR(out_there["accuracy_mean_m"].get<double>(), at_zero["accuracy_mean_m"].get<double>(), 2e-4);
  EXPECT_NEAR(out_there["completeness"].get<double>(), at_zero["completeness"].get<double>(), 0.005);
  EXPECT_LT(out_there["accuracy_mean_m"].get<double>(), 0.02);

  // The file loads, describes and re-meshes itself; its mesh states the origin, and scored
  // against the far truth it is the run's mesh.
  const LoadedMap map = LoadMap(dir + "/far.cmap");
  EXPECT_EQ(map.info.origin.vector(), origin);
  EXPECT_EQ(MapInfo(dir + "/far.cmap")["origin"][0].get<double>(), origin.x());
  MeshMapOptions mesh_options;
  mesh_options.map = dir + "/far.cmap";
  mesh_options.mesh = SmallRun().mapper.mesh;
  MeshMap(mesh_options, dir + "/remeshed");
  const Mesh remeshed = ReadPlyMesh(dir + "/remeshed/mesh.ply");
  EXPECT_EQ(remeshed.origin, origin);
  const MeshAccuracy acc = EvaluateMesh(remeshed, ReadPlyMesh(dir + "/truth_far.ply"), 0.05);
  EXPECT_NEAR(acc.mean, out_there["accuracy_mean_m"].get<double>(), 1e-4);
  // A resume with nothing left keeps the map and its origin.
  RunOptions resumed = SmallRun();
  resumed.resume = resumed.save_map = dir + "/far.cmap";
  MapSequence(far_lap, resumed, dir + "/resumed");
  EXPECT_EQ(LoadMap(dir + "/far.cmap").info.origin.vector(), origin);
  EXPECT_EQ(LoadMap(dir + "/far.cmap").info.frames, 6);

  // Control: pinned at the world origin, the far lap lies beyond what a map holds, and is refused
  // before anything is written.
  RunOptions pinned = SmallRun();
  pinned.mapper.origin = {false, 0, 0, 0};
  pinned.save_map = dir + "/pinned.cmap";
  try {
    MapSequence(far_lap, pinned, dir + "/pinned");
    ADD_FAILURE() << "mapped 30 km from a pinned origin";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mapper.origin (0, 0, 0): a camera lies farther from it"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/pinned.cmap"));
}

TEST(MapTools, TwoHalvesMergedGiveTheMapOfAllFrames) {
  // Accumulated weights are a weighted mean, so the order of fusion does not matter: the two
  // halves' maps merged must equal one map of every frame (up to float rounding). Carving and the
  // footprint search are off: they act on what a map has (or has not) already seen, which the
  // other half's map has not.
  TsdfOptions o = testing::AnalyticTsdfOptions(0.05f, IntegratorKind::kProjective, DistanceModel::kPlane);
  o.carving = false;
  o.footprint_search = false;
  const std::vector<Transform> poses = testing::SpherePoses();
  const std::vector<Transform> first(poses.begin(), poses.begin() + 7), second(poses.begin() + 7, poses.end());
  const std::string dir = testing::FreshTempDir("merge");
  MapFileInfo info;
  info.tsdf = o;
  info.frames = 7;
  SaveMap(dir + "/a.cmap", FuseSphere(first, o), nullptr, info);
  SaveMap(dir + "/b.cmap", FuseSphere(second, o), nullptr, info);
  const nlohmann::json report = MergeMaps(dir + "/a.cmap", dir + "/b.cmap", dir + "/ab.cmap");
  EXPECT_GT(report["voxels_seen_in_both"].get<int>(), 1000);
  const LoadedMap merged = LoadMap(dir + "/ab.cmap");
  EXPECT_EQ(merged.info.frames, 14);
  const TsdfLayer all = FuseSphere(poses, o);
  ASSERT_EQ(merged.tsdf.SortedIndices(), all.SortedIndices());
  double worst_distance = 0, worst_weight = 0, worst_std = 0;
  std::size_t other_counts = 0, spread = 0;
  for (const BlockIndex& index : all.SortedIndices())
    for (int i = 0; i < all.geometry().voxels_per_block(); ++i) {
      const TsdfVoxel &x = merged.tsdf.Find(index)->voxel(i), &y = all.Find(index)->voxel(i);
      worst_distance = std::max(worst_distance, static_cast<double>(std::abs(x.distance - y.distance)));
      worst_weight = std::max(worst_weight, static_cast<double>(std::abs(x.weight - y.weight)));
      if (y.weight > 0 && !y.free_space) {
        worst_std = std::max(worst_std, std::abs(std::sqrt(static_cast<double>(x.distance_variance)) -
                                                 std::sqrt(static_cast<double>(y.distance_variance))));
        other_counts += x.observations != y.observations;
        spread += y.distance_variance > 1e-8;
      }
    }
  EXPECT_LT(worst_distance, 1e-5);
  EXPECT_LT(worst_weight, 1e-4);
  // The distance statistics too: the spread (Chan's parallel form) and the frame counts.
  EXPECT_LT(worst_std, 1e-4);
  EXPECT_EQ(other_counts, 0u);
  EXPECT_GT(spread, 100u);
  // Control: either half alone is far from it.
  const LoadedMap half = LoadMap(dir + "/a.cmap");
  EXPECT_LT(half.tsdf.size(), all.size());

  // Origins a whole number of blocks apart (as automatic origins are): B's blocks shift onto A's
  // grid and the merge is the same map. Half a block apart, the grids differ and it is refused.
  MapFileInfo moved = info;
  const float block = o.voxel_size * o.voxels_per_side;
  moved.origin = {3 * block, -2 * block, 0};
  TsdfLayer second_moved(all.geometry());
  const TsdfLayer second_map = FuseSphere(second, o);
  for (const BlockIndex& index : second_map.SortedIndices()) {
    TsdfBlock& to = second_moved.Allocate({index.x - 3, index.y + 2, index.z});
    std::copy(second_map.Find(index)->begin(), second_map.Find(index)->end(), to.begin());
    to.summary = second_map.Find(index)->summary;
  }
  SaveMap(dir + "/b_moved.cmap", second_moved, nullptr, moved);
  MergeMaps(dir + "/a.cmap", dir + "/b_moved.cmap", dir + "/ab_moved.cmap");
  EXPECT_TRUE(BitIdentical(LoadMap(dir + "/ab_moved.cmap").tsdf, merged.tsdf));
  moved.origin.x += 0.5 * block;
  SaveMap(dir + "/b_half.cmap", second_moved, nullptr, moved);
  try {
    MergeMaps(dir + "/a.cmap", dir + "/b_half.cmap", dir + "/bad.cmap");
    ADD_FAILURE() << "merged grids half a block apart";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a whole number of"), std::string::npos) << e.what();
  }

  // Another grid, or another update rule, is refused by name.
  TsdfOptions coarse = o;
  coarse.voxel_size = 0.1f;
  coarse.truncation = 0.4f;
  info.tsdf = coarse;
  SaveMap(dir + "/coarse.cmap", FuseSphere(first, coarse), nullptr, info);
  try {
    MergeMaps(dir + "/a.cmap", dir + "/coarse.cmap", dir + "/bad.cmap");
    ADD_FAILURE() << "merged two grids";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("coarse.cmap: voxel size 0.1 m"), std::string::npos) << e.what();
  }
  TsdfOptions averaged = o;
  averaged.weight_update = WeightUpdate::kAverage;
  info.tsdf = averaged;
  SaveMap(dir + "/averaged.cmap", FuseSphere(first, averaged), nullptr, info);
  try {
    MergeMaps(dir + "/a.cmap", dir + "/averaged.cmap", dir + "/bad.cmap");
    ADD_FAILURE() << "merged two update rules";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("weight update 'average' differs"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.cmap"));
}

// An empty result has no accuracy: a mesh with no vertex (every voxel under the mesh thresholds)
// reports null with the reason, not the perfect 0 mm an average over nothing gives, and zero
// completeness. Control: the same run's unthresholded mesh, which has vertices, reports a number.
TEST(MapTools, AnEmptyMeshReportsNoAccuracyWithItsReason) {
  const sim::Simulation sim = QuarterSizeLap(4);
  const std::string dir = testing::FreshTempDir("empty_mesh");
  WritePly(dir + "/truth.ply", sim::WorldMesh(sim.world, 0.1));
  StereoSequence sequence = SimulatedSequence(sim);
  sequence.ground_truth_mesh = dir + "/truth.ply";
  RunOptions o = SmallRun();
  o.mapper.mesh.min_weight = 1e9f;
  const nlohmann::json m = MapSequence(sequence, o, dir + "/run");
  EXPECT_EQ(m["map"]["mesh_vertices"], 0);
  EXPECT_TRUE(m["accuracy_mean_m"].is_null()) << m["accuracy_mean_m"];
  EXPECT_TRUE(m["accuracy_p90_m"].is_null());
  EXPECT_EQ(m["accuracy_missing"], "the mesh is empty: no voxel passes the mesh thresholds");
  EXPECT_EQ(m["completeness"].get<double>(), 0.0);
  ASSERT_TRUE(m["accuracy_mean_m_unthresholded"].is_number());
  EXPECT_GT(m["accuracy_mean_m_unthresholded"].get<double>(), 0.0);
  EXPECT_LT(m["accuracy_mean_m_unthresholded"].get<double>(), 0.05);
  EXPECT_FALSE(m.contains("accuracy_missing_unthresholded"));
}

// A run killed while it spilled blocks (SIGKILL skips every clean-up) leaves its spill file; the
// next run into the folder removes it, and leaves other files alone (the control).
TEST(MapTools, ARunRemovesTheSpillFileOfAKilledOne) {
  const sim::Simulation sim = QuarterSizeLap(2);
  const std::string out = testing::FreshTempDir("stale_spill") + "/run";
  std::filesystem::create_directories(out);
  std::ofstream(out + "/map.spill.tmp-99999") << std::string(4096, 'x');
  std::ofstream(out + "/notes.txt") << "mine\n";
  MapSequence(SimulatedSequence(sim), SmallRun(), out);
  EXPECT_FALSE(std::filesystem::exists(out + "/map.spill.tmp-99999"));
  EXPECT_TRUE(std::filesystem::exists(out + "/notes.txt"));
  EXPECT_TRUE(std::filesystem::exists(out + "/metrics.json"));
}

}  // namespace
}  // namespace confmap
