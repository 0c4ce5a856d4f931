// Fusion of noisy depth against analytic truth: a plane and a sphere under depth noise σ = k·z²
// and under stereo-like disparity noise (z = f·B / (d + n)), for both integrators. Clean depth
// alone cannot tell a fusion rule that averages measurements from one that keeps the last or the
// loudest of them.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "confmap/eval/mesh_metrics.h"
#include "confmap/mesh/marching_cubes.h"
#include "confmap/sim/render.h"
#include "confmap/tsdf/tsdf_integrator.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

constexpr float kVoxel = 0.05f;

enum class Noise { kNone, kDepth, kDisparity };

struct NoiseModel {
  Noise kind = Noise::kNone;
  double amount = 0;          // k of σ = k·z² (kDepth), σ_d in pixels (kDisparity)
  double focal_baseline = 0;  // f·B, pixel·metres (kDisparity)
};

TsdfOptions Options(IntegratorKind kind, DistanceModel distance = DistanceModel::kRay) {
  return testing::AnalyticTsdfOptions(kVoxel, kind, distance);
}

DepthFrame NoisyFrame(const sim::Scene& scene, const PinholeCamera& cam, const Transform& pose, const NoiseModel& noise,
                      uint64_t seed) {
  DepthFrame frame = testing::RenderFrame(scene, cam, pose);
  if (noise.kind == Noise::kDepth) frame.depth = sim::AddDepthNoise(frame.depth, noise.amount, seed);
  if (noise.kind == Noise::kDisparity)
    frame.depth = sim::AddDisparityNoise(frame.depth, noise.focal_baseline, noise.amount, seed);
  return frame;
}

TsdfLayer Fuse(const sim::Scene& scene, const std::vector<Transform>& poses, const TsdfOptions& o,
               const PinholeCamera& cam, const NoiseModel& noise) {
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  const auto integrator = MakeTsdfIntegrator(o);
  for (std::size_t k = 0; k < poses.size(); ++k) integrator->Integrate(NoisyFrame(scene, cam, poses[k], noise, 17 + k), layer);
  return layer;
}

using Truth = std::function<double(const Eigen::Vector3d&)>;  // analytic signed distance
using Region = std::function<bool(const Eigen::Vector3d&)>;   // where every view sees the surface

// Mean distance of the mesh's vertices in `region` to the analytic surface.
double MeshError(const TsdfLayer& layer, const Truth& truth, const Region& region) {
  const Mesh mesh = ExtractMesh(layer, MeshOptions{});
  double sum = 0;
  int n = 0;
  for (const auto& v : mesh.vertices) {
    if (!region(v.cast<double>())) continue;
    sum += std::abs(truth(v.cast<double>()));
    ++n;
  }
  EXPECT_GT(n, 100);
  return n > 0 ? sum / n : INFINITY;
}

// Mean |Φ − truth| over observed voxels in `region` within a voxel of the surface (meaningful for
// the plane, where the ray distance along a near-normal ray is close to the Euclidean one).
double NearSurfaceError(const TsdfLayer& layer, const Truth& truth, const Region& region) {
  const GridGeometry& g = layer.geometry();
  double sum = 0;
  int n = 0;
  for (const BlockIndex& b : layer.SortedIndices()) {
    const auto& block = *layer.Find(b);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const TsdfVoxel& v = block.voxel(i);
      const Eigen::Vector3d c = g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i))).cast<double>();
      if (v.weight <= 0 || !region(c) || std::abs(truth(c)) >= kVoxel) continue;
      sum += std::abs(v.distance - truth(c));
      ++n;
    }
  }
  EXPECT_GT(n, 100);
  return n > 0 ? sum / n : INFINITY;
}

// Mean |Φ_a − Φ_b| over voxels both layers observed in `region` within two voxels of the surface.
double Disagreement(const TsdfLayer& a, const TsdfLayer& b, const Truth& truth, const Region& region) {
  const GridGeometry& g = a.geometry();
  double sum = 0;
  int n = 0;
  for (const BlockIndex& bi : a.SortedIndices()) {
    const auto& block = *a.Find(bi);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      const GlobalVoxelIndex gv = g.GlobalOf(bi, g.FromLinear(i));
      const Eigen::Vector3d c = g.VoxelCenter(gv).cast<double>();
      const TsdfVoxel& va = block.voxel(i);
      const TsdfVoxel* vb = b.FindVoxel(gv);
      if (va.weight <= 0 || !vb || vb->weight <= 0 || !region(c) || std::abs(truth(c)) >= 2 * kVoxel) continue;
      sum += std::abs(va.distance - vb->distance);
      ++n;
    }
  }
  EXPECT_GT(n, 100);
  return n > 0 ? sum / n : INFINITY;
}

// Mean |z_noisy − z| of one frame's valid pixels: how far a single unfused measurement errs.
double RawDepthError(const sim::Scene& scene, const PinholeCamera& cam, const Transform& pose, const NoiseModel& noise) {
  const cv::Mat exact = testing::RenderFrame(scene, cam, pose).depth;
  const cv::Mat noisy = NoisyFrame(scene, cam, pose, noise, 17).depth;
  double sum = 0;
  int n = 0;
  for (int v = 0; v < exact.rows; ++v)
    for (int u = 0; u < exact.cols; ++u)
      if (exact.at<float>(v, u) > 0 && noisy.at<float>(v, u) > 0) {
        sum += std::abs(noisy.at<float>(v, u) - exact.at<float>(v, u));
        ++n;
      }
  return sum / std::max(1, n);
}

// The plane z = 0 seen from 2.4 m by 30 cameras looking down from a 0.4 m circle.
std::vector<Transform> PlaneFromAbove() {
  std::vector<Transform> poses;
  for (int i = 0; i < 30; ++i) {
    const double a = 2 * M_PI * i / 30;
    poses.push_back(testing::LookAt({0.4 * std::cos(a), 0.4 * std::sin(a), 2.4}, {0.1 * std::cos(3 * a), 0.1 * std::sin(2 * a), 0}));
  }
  return poses;
}
const Truth kPlaneTruth = [](const Eigen::Vector3d& p) { return p.z(); };
const Region kPlaneCentre = [](const Eigen::Vector3d& p) { return std::abs(p.x()) < 0.6 && std::abs(p.y()) < 0.5; };

// A stereo rig of the small camera's focal length: f·B = 240 px · 0.1 m.
PinholeCamera StereoCamera() { return testing::SmallCamera(320, 240); }
constexpr double kFocalBaseline = 240 * 0.1;

// The quick check: a ray bundle must count its points. Far-side stereo outliers scatter
// into voxels behind the plane, one or two points each; a bundle that pulled as hard as the
// surface voxels' bundles of dozens of points dragged the zero crossing back (12.5 mm measured on
// this setup before bundles were weighted by their points, 2.5 mm after; projective 8.3 mm).
TEST(TsdfNoisyDepth, RaycastBundlesCountTheirPointsOnAPlaneUnderDisparityNoise) {
  const sim::Scene scene = testing::GroundPlaneScene();
  const NoiseModel noise{Noise::kDisparity, 0.3, kFocalBaseline};
  const PinholeCamera cam = StereoCamera();
  const auto poses = PlaneFromAbove();
  const TsdfLayer layer = Fuse(scene, poses, Options(IntegratorKind::kRaycast), cam, noise);
  const double raycast = MeshError(layer, kPlaneTruth, kPlaneCentre);
  const double phi = NearSurfaceError(layer, kPlaneTruth, kPlaneCentre);
  const double projective =
      MeshError(Fuse(scene, poses, Options(IntegratorKind::kProjective), cam, noise), kPlaneTruth, kPlaneCentre);
  // Controls: one frame's depth errs by centimetres, and exact depth meshes to a fraction of a millimetre.
  const double raw = RawDepthError(scene, cam, poses[0], noise);
  const double exact = MeshError(Fuse(scene, poses, Options(IntegratorKind::kRaycast), cam, {}), kPlaneTruth, kPlaneCentre);
  std::cout << "raycast " << 1e3 * raycast << " mm (Φ " << 1e3 * phi << " mm), projective " << 1e3 * projective << " mm, raw depth " << 1e3 * raw
            << " mm, exact depth " << 1e3 * exact << " mm\n";
  EXPECT_GT(raw, 0.04);      // measured 58.7 mm
  EXPECT_LT(exact, 0.0005);  // measured 0.09 mm
  EXPECT_LT(raycast, 0.004);  // measured 2.52 mm (12.5 mm with one point's weight per bundle)
  EXPECT_LT(phi, 0.0045);     // measured 3.00 mm
}

struct Case {
  const char* name;
  sim::Scene scene;
  std::vector<Transform> poses;
  Truth truth;
  Region region;
};

std::vector<Case> Cases() {
  const double radius = 0.8;
  return {{"plane", testing::GroundPlaneScene(), PlaneFromAbove(), kPlaneTruth, kPlaneCentre},
          {"sphere", testing::SphereScene(Eigen::Vector3d::Zero(), radius), testing::SpherePoses(),
           [radius](const Eigen::Vector3d& p) { return p.norm() - radius; }, [](const Eigen::Vector3d&) { return true; }}};
}

// Bounds with margin over the measured values (mm, in the comments), ray distance (the stored
// distance that holds on noisy depth), constant weighting, accumulate.
struct Bounds {
  double projective, raycast;  // mean mesh vertex distance to the surface
  double disagreement;         // mean |Φ_projective − Φ_raycast| within two voxels of the surface
};

void ExpectWithin(const Case& c, const NoiseModel& noise, const Bounds& bounds) {
  const PinholeCamera cam = StereoCamera();
  const TsdfLayer p = Fuse(c.scene, c.poses, Options(IntegratorKind::kProjective), cam, noise);
  const TsdfLayer r = Fuse(c.scene, c.poses, Options(IntegratorKind::kRaycast), cam, noise);
  const double raw = RawDepthError(c.scene, cam, c.poses[0], noise);
  const double ep = MeshError(p, c.truth, c.region), er = MeshError(r, c.truth, c.region);
  const double disagreement = Disagreement(p, r, c.truth, c.region);
  std::cout << c.name << ": raw depth " << 1e3 * raw << " mm, mesh projective " << 1e3 * ep << " mm, raycast "
            << 1e3 * er << " mm, |Φp − Φr| " << 1e3 * disagreement << " mm\n";
  EXPECT_GT(raw, 1.5 * std::max(bounds.projective, bounds.raycast)) << c.name;  // control: fusion must average
  EXPECT_LT(ep, bounds.projective) << c.name;
  EXPECT_LT(er, bounds.raycast) << c.name;
  EXPECT_LT(disagreement, bounds.disagreement) << c.name;
}

// σ = 0.005·z²: 23 mm mean raw error on the plane at 2.4 m, 17 mm on the sphere.
TEST(TsdfNoisyDepth, PlaneAndSphereUnderDepthNoiseStayNearTheTruthAndIntegratorsAgree) {
  const NoiseModel noise{Noise::kDepth, 0.005, 0};
  const std::vector<Case> cases = Cases();
  ExpectWithin(cases[0], noise, {0.0025, 0.002, 0.0035});  // measured 1.32, 0.93, 1.69
  ExpectWithin(cases[1], noise, {0.008, 0.008, 0.016});    // measured 2.35, 6.07, 11.8
}

// σ_d = 0.3 px at f·B = 24 px·m: 59 mm mean raw error on the plane, 43 mm on the sphere, with the
// far-side tail of z = f·B / d. The projective integrator averages only a 3 × 3 window per voxel
// before its truncation sees the tail; the ray bundles average all of a voxel's points first.
TEST(TsdfNoisyDepth, PlaneAndSphereUnderDisparityNoiseStayNearTheTruthAndIntegratorsAgree) {
  const NoiseModel noise{Noise::kDisparity, 0.3, kFocalBaseline};
  const std::vector<Case> cases = Cases();
  ExpectWithin(cases[0], noise, {0.013, 0.004, 0.012});  // measured 8.31, 2.52, 8.25
  ExpectWithin(cases[1], noise, {0.015, 0.008, 0.026});  // measured 8.59, 5.18, 19.1
}

// The projective integrator fuses the mean depth of the 3 × 3 pixels around a voxel's pixel (on
// the same surface): a voxel spans about 5 × 5 pixels here, so one pixel per voxel fuses noise the
// merged integrator averages away. Control: the same fusion with the window off (the pixel alone).
TEST(TsdfNoisyDepth, ProjectiveDepthWindowAveragesThePixelsAVoxelSpans) {
  const sim::Scene scene = testing::GroundPlaneScene();
  const NoiseModel noise{Noise::kDepth, 0.005, 0};
  const PinholeCamera cam = StereoCamera();
  const auto poses = PlaneFromAbove();
  TsdfOptions window = Options(IntegratorKind::kProjective);
  ASSERT_EQ(window.depth_window, 1);  // the default
  TsdfOptions single = window;
  single.depth_window = 0;
  const double with_window = MeshError(Fuse(scene, poses, window, cam, noise), kPlaneTruth, kPlaneCentre);
  const double one_pixel = MeshError(Fuse(scene, poses, single, cam, noise), kPlaneTruth, kPlaneCentre);
  std::cout << "projective: window " << 1e3 * with_window << " mm, one pixel " << 1e3 * one_pixel << " mm\n";
  EXPECT_LT(with_window, 0.6 * one_pixel);
}

// A floor seen only at the bottom rows of a camera that glides along it (an ROV's tilted camera
// over a tank floor): the voxels above and below its nearest strip straddle the image's edge. A
// voxel whose footprint reaches into the image takes the border pixel, so the mesh reaches the
// first floor point any frame saw, within half a voxel, on both integrators (projective measured
// 0.8 cm short of it before then: 4.2 cm beyond).
TEST(TsdfNoisyDepth, FloorSeenOnlyAtTheImageEdgeIsMeshedUpToTheEdge) {
  const sim::Scene scene = testing::GroundPlaneScene();
  const PinholeCamera cam = StereoCamera();
  const double pitch = 40.0 * M_PI / 180.0, half_fov = std::atan(0.5 * cam.height / cam.fy);
  const double nearest = 1.0 / std::tan(pitch + half_fov);  // floor distance seen by the bottom row
  std::vector<Transform> poses;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d eye(-0.5 + 0.05 * i, 0.0, 1.0);
    poses.push_back(testing::LookAt(eye, eye + Eigen::Vector3d(0, std::cos(pitch), -std::sin(pitch))));
  }
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    const TsdfLayer layer = Fuse(scene, poses, Options(kind), cam, {Noise::kDepth, 0.002, 0});
    const Mesh mesh = ExtractMesh(layer, MeshOptions{});
    double first = INFINITY;  // the nearest meshed floor point in front of the cameras' middle
    for (const auto& v : mesh.vertices)
      if (std::abs(v.x()) < 0.2 && std::abs(v.z()) < 0.02) first = std::min(first, static_cast<double>(v.y()));
    std::cout << EnumToString(kind) << ": floor seen from " << nearest << " m, meshed from " << first << " m\n";
    EXPECT_LT(first, nearest + 0.5 * kVoxel) << EnumToString(kind);
    EXPECT_GT(first, nearest - kVoxel) << EnumToString(kind);  // nothing meshed that no frame saw
  }
}

// A pipe two voxels in radius stands on the floor, seen from 2 m by a camera gliding past it (the
// tank's vertical pipe): the voxels at its silhouettes have centres whose pixels see the floor far
// behind, or the pipe from behind it, though the pipe's rays cut their cubes. The projective
// integrator's footprint search gives them the pipe's depth, so its mesh wraps the pipe as far
// around as the merged integrator's. Control: the same fusion with the search off.
TEST(TsdfNoisyDepth, ProjectiveFootprintSearchMeshesAThinPipeUpToItsSilhouettes) {
  sim::Scene scene = testing::GroundPlaneScene();
  const double radius = 2 * kVoxel;
  scene.Add(std::make_shared<sim::Cylinder>(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d::UnitZ(), radius, 0.5));
  std::vector<Transform> poses;
  for (int i = 0; i < 15; ++i) {
    const Eigen::Vector3d eye(-0.35 + 0.05 * i, -2.0, 0.8);
    poses.push_back(testing::LookAt(eye, eye + Eigen::Vector3d(0, 1, -0.25)));
  }
  // The share of points of the pipe's near side (the 150° every camera sees, at mid-height) within
  // half a voxel of the mesh.
  auto coverage = [&](const TsdfOptions& o) {
    const Mesh mesh = ExtractMesh(Fuse(scene, poses, o, StereoCamera(), {Noise::kDepth, 0.002, 0}), MeshOptions{});
    const MeshDistance to_mesh(mesh, 0.5 * kVoxel);
    int near = 0, total = 0;
    for (double z = 0.3; z <= 0.7; z += 0.02)
      for (double angle = -75; angle <= 75; angle += 2.5, ++total) {
        const double a = angle * M_PI / 180;  // 0 faces the cameras
        near += to_mesh.Distance(Eigen::Vector3f(radius * std::sin(a), -radius * std::cos(a), z)) < 0.5 * kVoxel;
      }
    return static_cast<double>(near) / total;
  };
  TsdfOptions search = Options(IntegratorKind::kProjective);
  ASSERT_TRUE(search.footprint_search);  // the default
  TsdfOptions centre_only = search;
  centre_only.footprint_search = false;
  const double with_search = coverage(search), without = coverage(centre_only);
  const double merged = coverage(Options(IntegratorKind::kRaycast));
  std::cout << "pipe covered: projective " << with_search << " (search off " << without << "), merged " << merged << "\n";
  EXPECT_GE(with_search, merged - 0.04);        // measured 0.943 against 0.967
  EXPECT_LT(without, with_search - 0.07);       // measured 0.836
}

// A wall 40 cm thick with its top edge at z = 1 m, seen from below the edge with nothing behind
// it, on exact and noisy depth (σ = 0.005·z², 1.3 to 2 cm at the wall).
TEST(TsdfNoisyDepth, TheSpaceAboveAWallTopSeenFromBelowIsNotFusedAsInside) {
  sim::Scene scene;
  scene.Add(std::make_shared<sim::Box>(Eigen::Vector3d(0, -1.5, -0.5), Eigen::Vector3d(0.4, 1.5, 1.0)));
  std::vector<Transform> poses;
  for (double y : {-0.4, 0.0, 0.4}) poses.push_back(testing::LookAt({-1.6, y, 0.6}, {0, 0.5 * y, 0.75}));
  struct Counts {
    int above = 0;   // fused more than a voxel inside, but above the wall's top face
    int inside = 0;  // fused more than a voxel inside, and inside the wall
  };
  auto count = [&](bool guard, const NoiseModel& noise) {
    TsdfOptions o = Options(IntegratorKind::kProjective);
    o.silhouette_guard = guard;
    const TsdfLayer layer = Fuse(scene, poses, o, testing::SmallCamera(), noise);
    const GridGeometry& g = layer.geometry();
    Counts c;
    for (const BlockIndex& b : layer.SortedIndices())
      for (int i = 0; i < g.voxels_per_block(); ++i) {
        const TsdfVoxel& v = layer.Find(b)->voxel(i);
        if (!(v.weight > 0) || v.distance >= -kVoxel) continue;
        const Eigen::Vector3d p = g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i))).cast<double>();
        const double truth = scene.SignedDistance(p);
        c.above += truth > 0.0;
        c.inside += truth < -0.5 * kVoxel && p.z() < 0.9;
      }
    return c;
  };
  for (const NoiseModel& noise : {NoiseModel{}, NoiseModel{Noise::kDepth, 0.005, 0}}) {
    const Counts guarded = count(true, noise), unguarded = count(false, noise);
    std::cout << "above the wall: " << guarded.above << " guarded, " << unguarded.above << " not; inside it: "
              << guarded.inside << " and " << unguarded.inside << "\n";
    ASSERT_TRUE(Options(IntegratorKind::kProjective).silhouette_guard);  // the default
    EXPECT_GT(unguarded.above, 30);  // the control: without the guard the edge's shadow is an obstacle (95, 108)
    EXPECT_LE(guarded.above, unguarded.above / 10);  // measured 0
    // The wall itself keeps its inside band away from the edge.
    EXPECT_GT(guarded.inside, 500);
    EXPECT_GE(guarded.inside, 0.97 * unguarded.inside);
  }
}

}  // namespace
}  // namespace confmap
