// Shared fixtures for tests: cameras, look-at poses and depth frames rendered from the analytic
// scenes of confmap/sim, so every test compares against exact geometry.
#pragma once

#include <vector>

#include "confmap/sim/scene.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap::testing {

// A small pinhole camera (default 160×120, ~67° horizontal field of view).
PinholeCamera SmallCamera(int width = 160, int height = 120);

// T_world_cam of a camera at `eye` looking at `target`, image "up" along world +z.
Transform LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// `count` poses on a circle of `radius` around `center`, at `height` above it, looking at it.
std::vector<Transform> OrbitPoses(const Eigen::Vector3d& center, double radius, double height, int count);

// Noise-free depth frame of the scene; confidence/intensity left empty.
DepthFrame RenderFrame(const sim::Scene& scene, const PinholeCamera& camera, const Transform& T_world_cam,
                       double max_depth = 1e9);

sim::Scene SphereScene(const Eigen::Vector3d& center, double radius);
// 14 views of a sphere at the origin from all around it (2.6 to 2.8 m away), poles included.
std::vector<Transform> SpherePoses();
// The plane z = 0 (free space above it).
sim::Scene GroundPlaneScene();

// A closed room, the box [lo, hi] seen from inside, with one ball in it.
sim::Scene RoomScene(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& ball, double ball_radius);

// TSDF options for analytic tests: `voxel` metres, 8 voxels a block, τ = 4 voxels, constant
// weights accumulated, so a test's truth depends only on geometry.
TsdfOptions AnalyticTsdfOptions(float voxel, IntegratorKind kind, DistanceModel distance);

}  // namespace confmap::testing
