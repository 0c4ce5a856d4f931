#include "confmap/tsdf/tsdf_integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "confmap/core/error.h"
#include "tests/support/scenes.h"

namespace confmap {
namespace {

using testing::OrbitPoses;
using testing::RenderFrame;
using testing::SmallCamera;
using testing::SpherePoses;

constexpr float kVoxel = 0.05f;

TsdfOptions Options(IntegratorKind kind, DistanceModel distance = DistanceModel::kPlane) {
  return testing::AnalyticTsdfOptions(kVoxel, kind, distance);
}

TsdfLayer Fuse(const sim::Scene& scene, const std::vector<Transform>& poses, const TsdfOptions& o,
               const PinholeCamera& cam = SmallCamera()) {
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  for (const auto& pose : poses) integrator->Integrate(RenderFrame(scene, cam, pose), layer);
  return layer;
}

template <typename Fn>
void ForEachObservedVoxel(const TsdfLayer& layer, Fn fn) {
  const GridGeometry& g = layer.geometry();
  for (const BlockIndex& b : layer.SortedIndices()) {
    const auto& block = *layer.Find(b);
    for (int i = 0; i < g.voxels_per_block(); ++i) {
      if (block.voxel(i).weight <= 0) continue;
      fn(g.GlobalOf(b, g.FromLinear(i)), g.VoxelCenter(g.GlobalOf(b, g.FromLinear(i))).cast<double>(), block.voxel(i));
    }
  }
}

std::vector<Transform> PlanePoses() {
  std::vector<Transform> poses = OrbitPoses(Eigen::Vector3d(0.3, -0.2, 0), 1.2, 1.6, 5);
  poses.push_back(testing::LookAt(Eigen::Vector3d(0.1, 0.1, 2.0), Eigen::Vector3d(0, 0, 0)));
  return poses;
}

TEST(TsdfIntegrator, PlaneDistanceWithinTenthOfVoxelInsideTheBand) {
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    const TsdfOptions o = Options(kind);
    const TsdfLayer layer = Fuse(testing::GroundPlaneScene(), PlanePoses(), o);
    int checked = 0;
    double worst = 0;
    ForEachObservedVoxel(layer, [&](const GlobalVoxelIndex&, const Eigen::Vector3d& c, const TsdfVoxel& v) {
      const double truth = c.z();
      if (std::abs(truth) >= o.truncation - kVoxel) return;  // the band's last voxel mixes truncated values
      worst = std::max(worst, std::abs(v.distance - truth));
      ++checked;
    });
    EXPECT_GT(checked, 5000) << EnumToString(kind);
    EXPECT_LT(worst, 0.1 * kVoxel) << EnumToString(kind);
  }
}

double Percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return values.empty() ? INFINITY : values[std::min(values.size() - 1, static_cast<std::size_t>(p * values.size()))];
}

TEST(TsdfIntegrator, SphereDistanceMatchesAnalyticNearTheSurface) {
  const double radius = 0.8;
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), radius);
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    const TsdfOptions o = Options(kind);
    const TsdfLayer layer = Fuse(scene, SpherePoses(), o);
    std::vector<double> near, band;
    ForEachObservedVoxel(layer, [&](const GlobalVoxelIndex&, const Eigen::Vector3d& c, const TsdfVoxel& v) {
      const double truth = c.norm() - radius;
      const double error = std::abs(v.distance - truth) / kVoxel;
      if (std::abs(truth) < kVoxel) near.push_back(error);
      if (std::abs(truth) < o.truncation - kVoxel) band.push_back(error);
    });
    EXPECT_GT(near.size(), 2000u);
    // A tangent plane fitted within τ of the measured point errs on a sphere by up to
    // s²·sin²θ / 2R (s ≤ τ the distance along the ray, θ the viewing angle): 0.5 voxel here at
    // grazing views. Near the surface most voxels are far better than that.
    EXPECT_LT(Percentile(near, 0.5), 0.1) << EnumToString(kind);
    EXPECT_LT(Percentile(near, 0.9), 0.25) << EnumToString(kind);
    EXPECT_LT(Percentile(band, 0.99), 0.5) << EnumToString(kind);
  }
}

TEST(TsdfIntegrator, RayDistanceOverestimatesObliqueSurfaces) {
  // The Voxblox distance model measures along the ray: on a plane seen at θ it stores d / cos θ.
  const TsdfOptions o = Options(IntegratorKind::kProjective, DistanceModel::kRay);
  const TsdfLayer layer = Fuse(testing::GroundPlaneScene(), {testing::LookAt({2.0, 0, 1.0}, {0, 0, 0})}, o);
  int over = 0, total = 0;
  ForEachObservedVoxel(layer, [&](const GlobalVoxelIndex&, const Eigen::Vector3d& c, const TsdfVoxel& v) {
    if (c.z() < 2 * kVoxel || c.z() > 3 * kVoxel) return;
    ++total;
    if (v.distance > c.z() * 1.3) ++over;
  });
  EXPECT_GT(total, 100);
  EXPECT_GT(over, total / 2);
}

// The projective integrator rules out blocks, groups of bricks and bricks from their corners and
// the depth tiles under them. Against a brute-force projection of every voxel centre: each voxel
// that lands on a pixel of a smooth surface, well inside the band of that pixel's depth, must
// have been updated, whatever the block size.
TEST(TsdfIntegrator, ProjectiveUpdatesEveryVoxelWellInsideTheBandOfItsPixel) {
  const sim::Scene scene =
      testing::RoomScene(Eigen::Vector3d(-2, -2, 0), Eigen::Vector3d(2, 2, 2.5), Eigen::Vector3d(0.4, 0.3, 0.6), 0.5);
  const PinholeCamera cam = SmallCamera();
  const Transform pose = testing::LookAt(Eigen::Vector3d(-1.2, -1.0, 1.6), Eigen::Vector3d(0.5, 0.4, 0.5));
  const DepthFrame frame = RenderFrame(scene, cam, pose);
  for (int voxels_per_side : {8, 16, 32}) {
    TsdfOptions o = Options(IntegratorKind::kProjective, DistanceModel::kRay);
    o.voxels_per_side = voxels_per_side;
    TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
    MakeTsdfIntegrator(o)->Integrate(frame, layer);
    const Transform T_cam_world = pose.inverse();
    int checked = 0, missing = 0;
    for (double x = -2.0; x <= 2.0; x += kVoxel)
      for (double y = -2.0; y <= 2.0; y += kVoxel)
        for (double z = 0.0; z <= 2.5; z += kVoxel) {
          const GlobalVoxelIndex g = layer.geometry().VoxelOf(Eigen::Vector3f(x, y, z));
          const Eigen::Vector3d p = T_cam_world * layer.geometry().VoxelCenter(g).cast<double>();
          if (p.z() < 0.1) continue;
          const int u = static_cast<int>(std::lround(cam.fx * p.x() / p.z() + cam.cx));
          const int v = static_cast<int>(std::lround(cam.fy * p.y() / p.z() + cam.cy));
          if (u < 1 || v < 1 || u + 1 >= cam.width || v + 1 >= cam.height) continue;
          const float d = frame.depth.at<float>(v, u);
          bool smooth = d > 0.0f;
          for (int dv = -1; dv <= 1; ++dv)
            for (int du = -1; du <= 1; ++du) smooth &= std::abs(frame.depth.at<float>(v + dv, u + du) - d) < 0.02f * d;
          const double along = (d - p.z()) * p.norm() / p.z();
          if (!smooth || std::abs(along) > o.truncation - 1.5 * kVoxel) continue;
          ++checked;
          const TsdfVoxel* voxel = layer.FindVoxel(g);
          if (!voxel || !(voxel->weight > 0.0f)) ++missing;
        }
    EXPECT_GT(checked, 3000) << voxels_per_side;
    EXPECT_EQ(missing, 0) << "of " << checked << ", " << voxels_per_side << " voxels a block side";
  }
}

TEST(TsdfIntegrator, ProjectiveAndRaycastAgree) {
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d(0.1, -0.05, 0.02), 0.7);
  const TsdfLayer a = Fuse(scene, SpherePoses(), Options(IntegratorKind::kProjective));
  const TsdfLayer b = Fuse(scene, SpherePoses(), Options(IntegratorKind::kRaycast));
  double sum = 0;
  int n = 0;
  ForEachObservedVoxel(a, [&](const GlobalVoxelIndex& gv, const Eigen::Vector3d&, const TsdfVoxel& va) {
    const TsdfVoxel* vb = b.FindVoxel(gv);
    if (!vb || vb->weight <= 0 || std::abs(va.distance) > 2 * kVoxel) return;
    sum += std::abs(va.distance - vb->distance);
    ++n;
  });
  EXPECT_GT(n, 3000);
  EXPECT_LT(sum / n, 0.1 * kVoxel);
}

// Voxel for voxel the same layers (every field), or not.
bool SameLayers(const TsdfLayer& a, const TsdfLayer& b) {
  if (a.SortedIndices() != b.SortedIndices()) return false;
  for (const BlockIndex& index : a.SortedIndices())
    for (int i = 0; i < a.geometry().voxels_per_block(); ++i) {
      const TsdfVoxel& x = a.Find(index)->voxel(i);
      const TsdfVoxel& y = b.Find(index)->voxel(i);
      if (std::memcmp(&x, &y, sizeof(TsdfVoxel)) != 0) return false;  // 20 bytes, no padding
    }
  return true;
}

// Threads split a frame's blocks, never a voxel's frames, so the map is the same to the bit. The
// maps compared are not empty, and the comparison sees a change: the same sphere with one frame
// fewer (the control) is another map.
TEST(TsdfIntegrator, ResultsDoNotDependOnThreadCount) {
  const sim::Scene scene = testing::SphereScene(Eigen::Vector3d::Zero(), 0.6);
  std::vector<Transform> fewer = SpherePoses();
  fewer.pop_back();
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    TsdfOptions o = Options(kind);
    o.weighting = Weighting::kInverseSquare;
    o.weight_update = WeightUpdate::kDecoupled;
    o.threads = 1;
    const TsdfLayer one = Fuse(scene, SpherePoses(), o);
    const TsdfLayer control = Fuse(scene, fewer, o);
    o.threads = 3;
    const TsdfLayer many = Fuse(scene, SpherePoses(), o);
    std::size_t observed = 0;
    for (const BlockIndex& b : one.SortedIndices())
      for (const TsdfVoxel& v : *one.Find(b)) observed += v.weight > 0;
    EXPECT_GT(observed, 10000u) << EnumToString(kind);
    EXPECT_TRUE(SameLayers(one, many)) << EnumToString(kind);
    EXPECT_FALSE(SameLayers(one, control)) << EnumToString(kind);
  }
}

TEST(TsdfIntegrator, CarvingRemovesAnObjectThatLeft) {
  sim::Scene with_ball = testing::GroundPlaneScene();
  with_ball.Add(std::make_shared<sim::Sphere>(Eigen::Vector3d(0, 0, 0.5), 0.3));
  const sim::Scene without_ball = testing::GroundPlaneScene();
  const auto poses = PlanePoses();
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    for (bool carving : {true, false}) {
      TsdfOptions o = Options(kind);
      o.carving = carving;
      TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
      auto integrator = MakeTsdfIntegrator(o);
      for (const auto& p : poses) integrator->Integrate(RenderFrame(with_ball, SmallCamera(), p), layer);
      for (int repeat = 0; repeat < 3; ++repeat)
        for (const auto& p : poses) integrator->Integrate(RenderFrame(without_ball, SmallCamera(), p), layer);
      // The top of the ball, 0.8 m above the floor: inside the old surface, far in front of the floor.
      const TsdfVoxel* top = layer.FindVoxel(layer.geometry().VoxelOf(Eigen::Vector3f(0.01f, 0.01f, 0.78f)));
      ASSERT_NE(top, nullptr);
      if (carving) {
        EXPECT_GT(top->distance, 0.0f) << EnumToString(kind);
      } else {
        EXPECT_LT(top->distance, 0.0f) << EnumToString(kind);
      }
    }
  }
}

TEST(TsdfIntegrator, FreeSpaceAllocationMarksWhatTheRaysCrossAsObservedFree) {
  const Transform pose = testing::LookAt({0.1, 0.05, 2.0}, {0, 0, 0});
  const DepthFrame frame = RenderFrame(testing::GroundPlaneScene(), SmallCamera(), pose);
  const Eigen::Vector3f high(0.06f, 0.03f, 1.2f), low(0.02f, 0.01f, 0.4f), band(0.01f, 0.02f, 0.1f);
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    for (float range : {0.0f, 0.6f}) {
      TsdfOptions o = Options(kind);
      o.allocate_free_space = true;
      o.free_space_distance = range;
      TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
      MakeTsdfIntegrator(o)->Integrate(frame, layer);
      const TsdfVoxel* h = layer.FindVoxel(layer.geometry().VoxelOf(high));
      const TsdfVoxel* l = layer.FindVoxel(layer.geometry().VoxelOf(low));
      ASSERT_NE(l, nullptr) << EnumToString(kind);
      EXPECT_GT(l->weight, 0.0f) << EnumToString(kind);
      EXPECT_FLOAT_EQ(l->weight, o.free_space_weight) << EnumToString(kind);
      EXPECT_FLOAT_EQ(l->distance, o.truncation) << EnumToString(kind);
      if (range == 0.0f) {
        ASSERT_NE(h, nullptr) << EnumToString(kind);
        EXPECT_FLOAT_EQ(h->distance, o.truncation) << EnumToString(kind);
      } else {
        EXPECT_TRUE(h == nullptr || h->weight == 0.0f) << EnumToString(kind);  // 1.2 m in front: beyond the range
      }
      // The band keeps its measured distance: a free-space mark never outweighs it.
      const TsdfVoxel* b = layer.FindVoxel(layer.geometry().VoxelOf(band));
      ASSERT_NE(b, nullptr);
      EXPECT_NEAR(b->distance, 0.125f, 0.1f * kVoxel) << EnumToString(kind);
    }
    // Off (the default): only the band is allocated.
    TsdfLayer layer(GridGeometry(kVoxel, 8));
    MakeTsdfIntegrator(Options(kind))->Integrate(frame, layer);
    EXPECT_EQ(layer.FindVoxel(layer.geometry().VoxelOf(low)), nullptr) << EnumToString(kind);
  }
}

TEST(TsdfIntegrator, FirstSurfaceMeasurementReplacesAFreeSpaceMark) {
  // Seen through first (the floor at z = 0), then just above a surface that appeared at z = 0.45.
  sim::Scene raised;
  raised.Add(std::make_shared<sim::Plane>(Eigen::Vector3d(0, 0, 0.45), Eigen::Vector3d(0, 0, 1)));
  const Transform pose = testing::LookAt({0.1, 0.05, 2.0}, {0, 0, 0});
  const Eigen::Vector3f p(0.02f, 0.01f, 0.52f);  // voxel centre 0.525: 7.5 cm above the raised floor
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast}) {
    // The second run may use another free_space_weight (a map reloaded with other options): the
    // mark is a flag on the voxel, not a weight to recognise.
    for (float second_weight : {1e-3f, 2e-3f}) {
      TsdfOptions o = Options(kind);
      o.allocate_free_space = true;
      o.weighting = Weighting::kConfidence;
      o.weight_update = WeightUpdate::kAverage;
      TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
      const auto first = MakeTsdfIntegrator(o);
      o.free_space_weight = second_weight;
      const auto second = MakeTsdfIntegrator(o);
      const sim::Scene floor = testing::GroundPlaneScene();
      for (const sim::Scene* scene : std::vector<const sim::Scene*>{&floor, &raised}) {
        DepthFrame frame = RenderFrame(*scene, SmallCamera(), pose);
        frame.confidence = cv::Mat(frame.depth.size(), CV_32F, cv::Scalar(0.6f));
        (scene == &floor ? first : second)->Integrate(frame, layer);
        if (scene == &floor) {
          ASSERT_TRUE(layer.FindVoxel(layer.geometry().VoxelOf(p))->free_space) << EnumToString(kind);
        }
      }
      const TsdfVoxel& v = *layer.FindVoxel(layer.geometry().VoxelOf(p));
      EXPECT_FALSE(v.free_space) << EnumToString(kind);
      EXPECT_NEAR(v.distance, 0.075f, 0.1f * kVoxel) << EnumToString(kind) << " " << second_weight;
      EXPECT_FLOAT_EQ(v.confidence, 0.6f) << EnumToString(kind) << " " << second_weight;
    }
  }
}

TEST(TsdfIntegrator, AveragingRulesFuseOneObservationPerVoxelPerFrame) {
  // The same frame seen upside down (camera rolled 180°, images rotated) reverses the raster order
  // of its rays. Fused once per voxel per frame, the averaging rules give the same voxels; fused
  // ray by ray, a voxel would keep what its last rays said.
  const PinholeCamera cam = SmallCamera();
  const Transform pose = testing::LookAt({0.2, -0.1, 1.6}, {0, 0, 0});
  Transform rolled = pose;
  rolled.linear() = pose.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  DepthFrame a = RenderFrame(testing::GroundPlaneScene(), cam, pose);
  a.confidence = cv::Mat(a.depth.size(), CV_32F);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) a.confidence.at<float>(v, u) = 0.2f + 0.8f * static_cast<float>((u * 7 + v * 13) % 10) / 9;
  DepthFrame b;
  b.camera = cam;
  b.T_world_cam = rolled;
  cv::flip(a.depth, b.depth, -1);
  cv::flip(a.confidence, b.confidence, -1);
  for (WeightUpdate update : {WeightUpdate::kAverage, WeightUpdate::kDecoupled}) {
    TsdfOptions o = Options(IntegratorKind::kRaycast, DistanceModel::kRay);
    o.weighting = Weighting::kConfidence;
    o.weight_update = update;
    TsdfLayer la(GridGeometry(o.voxel_size, o.voxels_per_side)), lb(GridGeometry(o.voxel_size, o.voxels_per_side));
    MakeTsdfIntegrator(o)->Integrate(a, la);
    MakeTsdfIntegrator(o)->Integrate(b, lb);
    double sum = 0;
    int n = 0;
    ForEachObservedVoxel(la, [&](const GlobalVoxelIndex& gv, const Eigen::Vector3d& c, const TsdfVoxel& va) {
      const TsdfVoxel* vb = lb.FindVoxel(gv);
      if (!vb || vb->weight <= 0 || std::abs(c.z()) > 2 * kVoxel) return;
      sum += std::abs(va.confidence - vb->confidence);
      ++n;
    });
    EXPECT_GT(n, 1000) << EnumToString(update);
    std::cout << EnumToString(update) << ": mean |Δ confidence| " << sum / n << "\n";
    EXPECT_LT(sum / n, 1e-4) << EnumToString(update);  // measured 0 (0.0104 fused ray by ray)
  }
}

// Twenty noisy frames of a plane from one pose, and the same twenty with three of them 3σ deeper:
// each band voxel counts twenty observations either way, and only the offset frames widen its
// distance spread. Both integrators, all three weight updates.
TEST(TsdfIntegrator, DistanceSpreadGrowsOnlyWhereFramesDisagree) {
  const PinholeCamera cam = SmallCamera();
  const Transform pose = testing::LookAt({0.2, -0.1, 1.6}, {0, 0, 0});
  const DepthFrame exact = RenderFrame(testing::GroundPlaneScene(), cam, pose);
  constexpr float kSigma = 0.01f;  // metres of depth noise per pixel
  auto frames = [&](int seed, bool offset) {
    std::vector<DepthFrame> out;
    for (int k = 0; k < 20; ++k) {
      DepthFrame f = exact;
      f.depth = exact.depth.clone();
      cv::Mat noise(f.depth.size(), CV_32F);
      cv::RNG(seed * 100 + k).fill(noise, cv::RNG::NORMAL, 0.0, kSigma);
      f.depth += noise;
      if (offset && (k == 14 || k == 17 || k == 19)) f.depth += 3 * kSigma;
      out.push_back(f);
    }
    return out;
  };
  // The median spread and the observation counts of the voxels near the plane.
  auto spread = [&](const TsdfOptions& o, const std::vector<DepthFrame>& fs, int* observations) {
    TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
    auto integrator = MakeTsdfIntegrator(o);
    for (const DepthFrame& f : fs) integrator->Integrate(f, layer);
    std::vector<double> stds;
    *observations = 0;
    ForEachObservedVoxel(layer, [&](const GlobalVoxelIndex&, const Eigen::Vector3d& c, const TsdfVoxel& v) {
      if (std::abs(c.z()) > kVoxel) return;
      stds.push_back(std::sqrt(v.distance_variance));
      *observations = std::max<int>(*observations, v.observations);
    });
    EXPECT_GT(stds.size(), 500u);
    return Percentile(stds, 0.5);
  };
  for (IntegratorKind kind : {IntegratorKind::kProjective, IntegratorKind::kRaycast})
    for (WeightUpdate update : {WeightUpdate::kAccumulate, WeightUpdate::kAverage, WeightUpdate::kDecoupled}) {
      SCOPED_TRACE(EnumToString(kind) + ", " + EnumToString(update));
      TsdfOptions o = Options(kind, DistanceModel::kRay);
      o.weight_update = update;
      int n_consistent = 0, n_again = 0, n_offset = 0, n_once = 0;
      const double consistent = spread(o, frames(1, false), &n_consistent);
      const double again = spread(o, frames(2, false), &n_again);  // control: other noise, no offset
      const double offset = spread(o, frames(1, true), &n_offset);
      const double once = spread(o, {frames(1, false).front()}, &n_once);
      std::printf("%s, %s: median distance std %.4f consistent, %.4f other noise, %.4f offset, %.4f once (m)\n",
                  EnumToString(kind).c_str(), EnumToString(update).c_str(), consistent, again, offset, once);
      EXPECT_EQ(n_consistent, 20);
      EXPECT_EQ(n_offset, 20);
      EXPECT_EQ(n_once, 1);
      EXPECT_EQ(once, 0.0);
      EXPECT_GT(consistent, 0.0);
      EXPECT_LT(consistent, kSigma);
      EXPECT_NEAR(again, consistent, 0.25 * consistent);
      EXPECT_GT(offset, 1.5 * consistent);
    }
}

TEST(TsdfIntegrator, ConfidenceImageSetsTheWeight) {
  TsdfOptions o = Options(IntegratorKind::kProjective);
  o.weighting = Weighting::kConfidence;
  o.weight_update = WeightUpdate::kAverage;
  const PinholeCamera cam = SmallCamera();
  DepthFrame frame = RenderFrame(testing::GroundPlaneScene(), cam, testing::LookAt({0, 0, 1.5}, {0.01, 0, 0}));
  frame.confidence = cv::Mat(cam.height, cam.width, CV_32F, cv::Scalar(0.6f));
  TsdfLayer layer(GridGeometry(o.voxel_size, o.voxels_per_side));
  auto integrator = MakeTsdfIntegrator(o);
  integrator->Integrate(frame, layer);
  const TsdfVoxel* v = layer.FindVoxel(layer.geometry().VoxelOf(Eigen::Vector3f(0.02f, 0.02f, 0.02f)));
  ASSERT_NE(v, nullptr);
  EXPECT_FLOAT_EQ(v->weight, 0.6f);  // the first observation's weight
  EXPECT_FLOAT_EQ(v->confidence, 0.6f);
}

TEST(TsdfIntegrator, RejectsFramesThatDoNotMatchTheCamera) {
  const PinholeCamera cam = SmallCamera();
  DepthFrame frame = RenderFrame(testing::GroundPlaneScene(), cam, testing::LookAt({0, 0, 1.5}, {0.01, 0, 0}));
  frame.confidence = cv::Mat(10, 10, CV_32F, cv::Scalar(1.0f));
  TsdfLayer layer(GridGeometry(kVoxel, 8));
  EXPECT_THROW(MakeTsdfIntegrator(Options(IntegratorKind::kProjective))->Integrate(frame, layer), Error);
  TsdfOptions bad = Options(IntegratorKind::kProjective);
  for (float truncation : {0.01f, 1000.0f, -1.0f}) {  // under a voxel, over 32 voxels, negative
    bad.truncation = truncation;
    try {
      MakeTsdfIntegrator(bad);
      ADD_FAILURE() << truncation;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("tsdf.truncation: must be 0 (4 voxels) or between one and 32 voxels"),
                std::string::npos)
          << e.what();
    }
  }
  bad.truncation = 0.0f;  // control: 0 is 4 voxels, and the integrator keeps the option as given
  EXPECT_FLOAT_EQ(MakeTsdfIntegrator(bad)->options().TruncationDistance(), 4 * bad.voxel_size);
  EXPECT_EQ(MakeTsdfIntegrator(bad)->options().truncation, 0.0f);
}

}  // namespace
}  // namespace confmap
