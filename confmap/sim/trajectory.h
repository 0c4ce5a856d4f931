// Camera paths through the simulated worlds. Owns: laps around the tank (a rounded rectangle
// inside the walls, the camera turned towards the nearer wall and tilted down), a transect over the
// fjord, and the timestamps of their frames. Poses are T_world_cam of the left camera (x right,
// y down, z forward; world z up). Does not own: the worlds' layout (worlds.h) or rendering.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "confmap/core/camera.h"
#include "confmap/sim/worlds.h"

namespace confmap::sim {

// One frame of a simulated trajectory: its exact stamp and the pose of the rectified left camera
// (which the simulator's data sets also give as the body frame).
struct TrajectoryPose {
  int64_t stamp_ns = 0;
  Transform T_world_cam = Transform::Identity();
};

struct TankLapOptions {
  double wall_distance = 1.5;    // metres from the path to the walls
  double height = 0.9;           // metres above the floor
  double tilt_deg = 16.0;        // camera pitched down from the horizontal
  double yaw_offset_deg = 60.0;  // camera turned from the direction of travel towards the outer wall
  double corner_radius = 1.0;    // metres: the path's turns at the tank's corners
};

template <class V>
void VisitFields(V& v, TankLapOptions& o) {
  v("wall_distance", o.wall_distance);
  v("height", o.height);
  v("tilt_deg", o.tilt_deg);
  v("yaw_offset_deg", o.yaw_offset_deg);
  v("corner_radius", o.corner_radius);
}

struct TransectOptions {
  double altitude = 2.5;   // metres above the mean seabed depth
  double tilt_deg = 40.0;  // camera pitched down from the horizontal
  double sway = 0.3;       // metres: amplitude of a sideways sinusoid (period 12 m)
  double start = 0.05;     // where the transect begins and ends along the seabed, as shares of its length
  double end = 0.95;
};

template <class V>
void VisitFields(V& v, TransectOptions& o) {
  v("altitude", o.altitude);
  v("tilt_deg", o.tilt_deg);
  v("sway", o.sway);
  v("start", o.start);
  v("end", o.end);
}

struct TrajectoryOptions {
  int laps = 1;                     // tank laps (1 or 2 in the method's experiments)
  int frames = 0;                   // frames in all; 0 = 150 per lap, or 150 for the transect
  int64_t start_ns = 1000000000;    // stamp of the first frame (1 s: positive, as data sets expect)
  TankLapOptions tank;
  TransectOptions fjord;
};

template <class V>
void VisitFields(V& v, TrajectoryOptions& o) {
  v("laps", o.laps);
  v("frames", o.frames);
  v("start_ns", o.start_ns);
  v("tank", o.tank);
  v("fjord", o.fjord);
}

constexpr int kFramesPerLap = 150;

void Validate(const TrajectoryOptions& options, const std::string& prefix = "trajectory");

// Camera at `position` looking along heading `yaw` (radians from world x towards y) tilted down
// by `tilt` (radians), with no roll.
Transform LookPose(const Eigen::Vector3d& position, double yaw, double tilt);

// `laps` laps counter-clockwise (seen from above), frames spread evenly along the path and
// stamped at rate_hz.
std::vector<TrajectoryPose> TankLaps(const TankOptions& tank, const TankLapOptions& options, int laps, int frames,
                                  double rate_hz, int64_t start_ns);
std::vector<TrajectoryPose> FjordTransect(const FjordOptions& fjord, const TransectOptions& options, int frames,
                                       double rate_hz, int64_t start_ns);

// The trajectory for world.name ("tank" or "fjord").
std::vector<TrajectoryPose> MakeTrajectory(const World& world, const TankOptions& tank, const FjordOptions& fjord,
                                        const TrajectoryOptions& options, double rate_hz);

}  // namespace confmap::sim
