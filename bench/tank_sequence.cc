#include "bench/tank_sequence.h"

#include <cmath>
#include <cstdlib>

#include "confmap/sim/worlds.h"

namespace confmap::bench {

int BenchFrames(int fallback) {
  const char* env = std::getenv("CONFMAP_BENCH_FRAMES");
  return env ? std::max(1, std::atoi(env)) : fallback;
}

TankSequence MakeTankSequence(int frames, int width, int height) {
  TankSequence seq;
  seq.scene = sim::MakeTank(sim::TankOptions{}, /*seed=*/1).scene;
  seq.camera = PinholeCamera{width / 2.0, width / 2.0, width / 2.0 - 0.5, height / 2.0 - 0.5, width, height};  // 90° HFOV
  const double tilt = 16.0 * M_PI / 180.0;
  for (int i = 0; i < frames; ++i) {
    const double s = (i + 0.5) / frames;
    const bool back = s >= 0.5;
    const double along = back ? 38.0 - (s - 0.5) * 2 * 36.0 : 2.0 + s * 2 * 36.0;
    const Eigen::Vector3d eye(along, back ? 4.2 : 2.25, 1.0);
    const double yaw = back ? M_PI / 2 : -M_PI / 2;  // face the wall at y = 6.45 on the way back, y = 0 out
    // Camera axes: z forward (towards the wall, pitched down), x right, y down.
    const Eigen::Vector3d forward(std::cos(yaw) * std::cos(tilt), std::sin(yaw) * std::cos(tilt), -std::sin(tilt));
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    Transform T = Transform::Identity();
    T.linear().col(0) = right;
    T.linear().col(1) = forward.cross(right);
    T.linear().col(2) = forward;
    T.translation() = eye;
    DepthFrame frame;
    frame.camera = seq.camera;
    frame.T_world_cam = T;
    frame.depth = sim::RenderDepth(seq.scene, seq.camera, T);
    seq.frames.push_back(frame);
  }
  return seq;
}

}  // namespace confmap::bench
