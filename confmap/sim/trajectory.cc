#include "confmap/sim/trajectory.h"

#include <algorithm>
#include <cmath>

#include "confmap/core/error.h"

namespace confmap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

int64_t Stamp(int64_t start_ns, int frame, double rate_hz) {
  return start_ns + static_cast<int64_t>(std::llround(frame * 1e9 / rate_hz));
}

void CheckRange(double value, double lo, double hi, const std::string& name, const char* expected) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) Fail("{}: expected {}, got {}", name, expected, value);
}

}  // namespace

void Validate(const TrajectoryOptions& o, const std::string& prefix) {
  if (o.laps < 1 || o.laps > 100) Fail("{}.laps: expected 1 to 100, got {}", prefix, o.laps);
  if (o.frames < 0 || o.frames > 1000000) Fail("{}.frames: expected 0 (default) to 1000000, got {}", prefix, o.frames);
  if (o.start_ns < 0) Fail("{}.start_ns: expected a stamp >= 0, got {}", prefix, o.start_ns);
  const std::string t = prefix + ".tank.", f = prefix + ".fjord.";
  CheckRange(o.tank.wall_distance, 0.2, 100, t + "wall_distance", "0.2 to 100 metres");
  CheckRange(o.tank.height, 0.05, 100, t + "height", "0.05 to 100 metres");
  CheckRange(o.tank.tilt_deg, -89, 89, t + "tilt_deg", "-89 to 89 degrees");
  CheckRange(o.tank.yaw_offset_deg, -180, 180, t + "yaw_offset_deg", "-180 to 180 degrees");
  CheckRange(o.tank.corner_radius, 0, 100, t + "corner_radius", "0 to 100 metres");
  CheckRange(o.fjord.altitude, 0.2, 100, f + "altitude", "0.2 to 100 metres");
  CheckRange(o.fjord.tilt_deg, -89, 89, f + "tilt_deg", "-89 to 89 degrees");
  CheckRange(o.fjord.sway, 0, 10, f + "sway", "0 to 10 metres");
  CheckRange(o.fjord.start, 0, 1, f + "start", "a share in [0, 1]");
  CheckRange(o.fjord.end, o.fjord.start, 1, f + "end", "a share in [start, 1]");
}

Transform LookPose(const Eigen::Vector3d& position, double yaw, double tilt) {
  const Eigen::Vector3d forward(std::cos(tilt) * std::cos(yaw), std::cos(tilt) * std::sin(yaw), -std::sin(tilt));
  const Eigen::Vector3d right(std::sin(yaw), -std::cos(yaw), 0);
  const Eigen::Vector3d down = forward.cross(right);
  Transform T = Transform::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = down;
  T.linear().col(2) = forward;
  T.translation() = position;
  return T;
}

std::vector<TrajectoryPose> TankLaps(const TankOptions& tank, const TankLapOptions& o, int laps, int frames,
                                  double rate_hz, int64_t start_ns) {
  Validate(tank);
  const double a0 = o.wall_distance, a1 = tank.length - o.wall_distance;
  const double b0 = o.wall_distance, b1 = tank.width - o.wall_distance;
  if (a1 - a0 < 0.2 || b1 - b0 < 0.2)
    Fail("trajectory.tank.wall_distance: {} m leaves no room for a lap in a {} x {} m tank", o.wall_distance,
         tank.length, tank.width);
  if (o.height >= tank.depth) Fail("trajectory.tank.height: {} m is not below the water surface at {} m", o.height, tank.depth);
  if (frames < 1) Fail("trajectory.frames: expected at least one frame, got {}", frames);
  const double r = std::min({o.corner_radius, 0.5 * (a1 - a0), 0.5 * (b1 - b0)});
  // A rounded rectangle, counter-clockwise from the start of the y = b0 side: four straights and
  // four quarter circles, each with its length.
  const double sx = a1 - a0 - 2 * r, sy = b1 - b0 - 2 * r, arc = 0.5 * kPi * r;
  const double perimeter = 2 * sx + 2 * sy + 4 * arc;
  const Eigen::Vector2d centres[4] = {{a1 - r, b0 + r}, {a1 - r, b1 - r}, {a0 + r, b1 - r}, {a0 + r, b0 + r}};
  const Eigen::Vector2d starts[4] = {{a0 + r, b0}, {a1, b0 + r}, {a1 - r, b1}, {a0, b1 - r}};
  const double lengths[4] = {sx, sy, sx, sy};
  auto at = [&](double s, Eigen::Vector2d& p, double& heading) {
    s = std::fmod(s, perimeter);
    for (int side = 0; side < 4; ++side) {
      const double dir = side * 0.5 * kPi;
      if (s <= lengths[side]) {
        p = starts[side] + s * Eigen::Vector2d(std::cos(dir), std::sin(dir));
        heading = dir;
        return;
      }
      s -= lengths[side];
      if (s <= arc || side == 3) {
        const double turn = r > 0 ? std::min(s, arc) / r : 0.0;
        p = centres[side] + r * Eigen::Vector2d(std::cos(dir - 0.5 * kPi + turn), std::sin(dir - 0.5 * kPi + turn));
        heading = dir + turn;
        return;
      }
      s -= arc;
    }
  };
  std::vector<TrajectoryPose> poses(frames);
  const double step = laps * perimeter / frames;
  for (int k = 0; k < frames; ++k) {
    Eigen::Vector2d p;
    double heading = 0;
    at(k * step, p, heading);
    poses[k].stamp_ns = Stamp(start_ns, k, rate_hz);
    poses[k].T_world_cam = LookPose({p.x(), p.y(), o.height}, heading - o.yaw_offset_deg * kDeg, o.tilt_deg * kDeg);
  }
  return poses;
}

std::vector<TrajectoryPose> FjordTransect(const FjordOptions& fjord, const TransectOptions& o, int frames, double rate_hz,
                                       int64_t start_ns) {
  Validate(fjord);
  if (frames < 1) Fail("trajectory.frames: expected at least one frame, got {}", frames);
  if (o.altitude >= fjord.depth) Fail("trajectory.fjord.altitude: {} m puts the camera above the water", o.altitude);
  const double x0 = o.start * fjord.length, x1 = o.end * fjord.length, period = 12.0;
  std::vector<TrajectoryPose> poses(frames);
  for (int k = 0; k < frames; ++k) {
    const double x = frames > 1 ? x0 + (x1 - x0) * k / (frames - 1) : x0;
    const double y = o.sway * std::sin(2 * kPi * x / period);
    const double slope = o.sway * 2 * kPi / period * std::cos(2 * kPi * x / period);
    poses[k].stamp_ns = Stamp(start_ns, k, rate_hz);
    poses[k].T_world_cam = LookPose({x, y, -fjord.depth + o.altitude}, std::atan(slope), o.tilt_deg * kDeg);
  }
  return poses;
}

std::vector<TrajectoryPose> MakeTrajectory(const World& world, const TankOptions& tank, const FjordOptions& fjord,
                                        const TrajectoryOptions& o, double rate_hz) {
  Validate(o);
  if (world.name == "tank") {
    const int frames = o.frames > 0 ? o.frames : kFramesPerLap * o.laps;
    return TankLaps(tank, o.tank, o.laps, frames, rate_hz, o.start_ns);
  }
  if (world.name == "fjord") return FjordTransect(fjord, o.fjord, o.frames > 0 ? o.frames : kFramesPerLap, rate_hz, o.start_ns);
  Fail("scene: '{}' is not one of tank|fjord", world.name);
}

}  // namespace confmap::sim
