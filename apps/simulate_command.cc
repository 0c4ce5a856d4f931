// confmap simulate: render an underwater stereo sequence with ground truth (depth, poses, mesh)
// into an EuRoC/ASL or TUM RGB-D folder, or a ROS 1 bag.
#include <memory>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/core/atomic_file.h"
#include "confmap/core/timer.h"
#include "confmap/sim/dataset.h"
#ifdef CONFMAP_WITH_ROS
#include "ros/bag_run.h"
#endif

namespace confmap::cli {
namespace {

std::function<void()> SetupSimulate(CLI::App& app) {
  auto o = std::make_shared<sim::SimulatorOptions>();
  auto out = std::make_shared<std::string>();
  AddConfigOption(app, *o);
  AddEnumOption(app, "--scene", o->scene, "World to simulate");
  app.add_option("--laps", o->trajectory.laps, "Laps around the tank")->capture_default_str();
  app.add_option("--frames", o->trajectory.frames, "Frames in all; 0 = 150 per lap (tank) or 150 (fjord)")
      ->capture_default_str();
  app.add_option("--turbidity", o->image.turbidity, "Attenuation coefficient beta, 1/m")->capture_default_str();
  app.add_option("--seed", o->seed, "Seed of textures, rocks and sensor noise")->capture_default_str();
  app.add_option("--width", o->camera.width, "Image width, pixels")->capture_default_str();
  app.add_option("--height", o->camera.height, "Image height, pixels")->capture_default_str();
  AddEnumOption(app, "--format", o->format, "Output layout");
  app.add_flag("--with-depth", o->depth_sensor.enabled,
               "Also write a depth sensor's depth and confidence (rosbag: /depth/image, /depth/camera_info, "
               "/confidence/image; tum: depth/ from the sensor, confidence/)");
  AddEnumOption(app, "--depth-encoding", o->depth_sensor.encoding, "Bag depth: metres or millimetres");
  AddEnumOption(app, "--confidence-convention", o->depth_sensor.confidence_convention,
                "Bag confidence: unit [0, 1] or zed (0-100, lower = more confident)");
  app.add_option("--out", *out, "Output folder")->required();
  return [o, out] {
    try {
      sim::Validate(*o);
    } catch (const Error& e) {
      // Name the flag the user typed as well as the option's path in the config file.
      static const std::pair<const char*, const char*> kFlags[] = {
          {"image.turbidity:", "--turbidity"}, {"trajectory.laps:", "--laps"}, {"trajectory.frames:", "--frames"},
          {"camera.width:", "--width"},        {"camera.height:", "--height"}, {"seed:", "--seed"}};
      const std::string message = e.what();
      for (const auto& [path, flag] : kFlags)
        if (message.rfind(path, 0) == 0) throw Error(std::string(flag) + " (" + message + ")");
      throw;
    }
    if (out->empty()) throw Error("--out: an output folder is required");
    const OutputFolder folder(*out);  // one simulate (or other confmap job) at a time
    sim::ClearSimulationFolder(*out);
    Timer timer;
    const std::string scene = EnumToString(o->scene);
    spdlog::info("simulate: {} scene, {}x{} stereo, turbidity {}/m, seed {}, writing {} to {}", scene, o->camera.width,
                 o->camera.height, o->image.turbidity, o->seed, EnumToString(o->format), *out);
    double last = -1e9;
    const sim::Progress progress = [&](std::size_t done, std::size_t total) {
      const double now = timer.Seconds();
      if (done == total || now - last >= 2.0) {
        spdlog::info("simulate: frame {}/{} ({:.1f} frames/s)", done, total, done / std::max(now, 1e-9));
        last = now;
      }
    };
#ifdef CONFMAP_WITH_ROS
    const sim::DatasetPaths paths = o->format == sim::DatasetFormat::kRosbag
                                        ? ros1::WriteSimulationBag(sim::MakeSimulation(*o), *o, *out, progress)
                                        : sim::WriteDataset(*o, *out, progress);
#else
    const sim::DatasetPaths paths = sim::WriteDataset(*o, *out, progress);
#endif
    spdlog::info("simulate: wrote {} frames, {} and {} in {:.1f} s", paths.frames, paths.mesh, paths.visible_mesh,
                 timer.Seconds());
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(simulate, "simulate",
                         "Render an underwater stereo sequence with ground truth (EuRoC or TUM RGB-D layout, or a ROS bag)",
                         SetupSimulate);

}  // namespace confmap::cli
