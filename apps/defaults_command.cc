// confmap defaults: print the default options of a command as the YAML its --config takes.
#include <cstdio>
#include <memory>

#include "apps/command.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/jobs/map_tools.h"
#include "confmap/sim/simulator.h"
#include "confmap/stereo/stereo.h"

namespace confmap::cli {
namespace {

std::function<void()> SetupDefaults(CLI::App& app) {
  auto which = std::make_shared<std::string>("run");
  auto preset = std::make_shared<std::string>(EnumToString(kDefaultPreset));
  app.add_option("command", *which, "Command whose options to print")
      ->check(CLI::IsMember({"run", "fuse-depth", "simulate", "stereo", "mesh"}))
      ->capture_default_str();
  app.add_option("--preset", *preset,
                 "Print the options as this preset sets them (run, fuse-depth and stereo; " + EnumChoices<Preset>() + ")")
      ->capture_default_str();
  return [which, preset] {
    const Preset p = EnumFromString<Preset>(*preset, "--preset");
    std::string yaml;
    if (*which == "run" || *which == "fuse-depth") {  // one job, one options struct
      RunOptions o;
      LoadWithPreset(YAML::Node(), "", p, o, o.mapper);
      yaml = PresetYamlLine(p) + OptionsToYaml(o);
    } else if (*which == "stereo") {
      StereoOptions o;
      LoadWithPreset(YAML::Node(), "", p, o, o);
      yaml = PresetYamlLine(p) + OptionsToYaml(o);
    } else if (p != kDefaultPreset) {
      Fail("--preset: only run, fuse-depth and stereo take a preset, not {}", *which);
    } else if (*which == "mesh") {
      MeshMapOptions o;
      yaml = OptionsToYaml(o);
    } else {
      sim::SimulatorOptions o;
      yaml = OptionsToYaml(o);
    }
    std::fputs(yaml.c_str(), stdout);
  };
}

}  // namespace

CONFMAP_REGISTER_COMMAND(defaults, "defaults", "Print a command's default options as YAML for --config", SetupDefaults);

}  // namespace confmap::cli
