// The `confmap` command line: each subcommand lives in its own `<name>_command.cc`, registers
// itself with CONFMAP_REGISTER_COMMAND, and is a thin shell over library calls. Subcommands
// throw confmap::Error for bad input; main prints `confmap: error: <message>` and exits 1.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "confmap/core/options.h"
#include "confmap/jobs/dataset_run.h"
#include "confmap/pipeline/mapper.h"
#include "confmap/pipeline/presets.h"

namespace confmap::cli {

// Adds the subcommand's options to `app` and returns what to run once the line is parsed.
using CommandSetup = std::function<std::function<void()>(CLI::App& app)>;

struct CommandInfo {
  std::string name, description;
  CommandSetup setup;
};

std::vector<CommandInfo>& Registry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, CommandSetup setup) {
    Registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

// argc/argv of the whole process, for `--config` pre-scanning.
int Argc();
const char* const* Argv();

// True when `app` is the subcommand on this process's command line.
inline bool Invoked(const CLI::App& app) {
  for (int i = 1; i < Argc(); ++i)
    if (app.get_name() == Argv()[i]) return true;
  return false;
}

// Options come from defaults, then the `--config` YAML file, then the command line. Subcommand
// setup runs before parsing, so the file is loaded here when this subcommand is the one invoked;
// the CLI options bound afterwards start from the file's values and override them.
template <typename Options>
void AddConfigOption(CLI::App& app, Options& options, const PresetHook& on_preset = {}) {
  // The value was read from argv above; the option is declared so that parsing accepts it.
  app.add_option_function<std::string>("--config", [](const std::string&) {},
                                       "YAML file of options (keys as in the echoed config.yaml); "
                                       "command-line options override it");
  const std::string path = ::confmap::FindArgument(Argc(), Argv(), "--config");
  if (Invoked(app) && !path.empty()) ::confmap::LoadOptionsFile(path, options, on_preset);
}

// --preset and --config: the preset (the command line's, else the config file's `preset` key,
// else realtime) is applied to `target` first, then the file, then the command line's values.
// Returns the preset applied, for the echo.
template <typename Options, typename Target>
Preset AddPresetAndConfigOptions(CLI::App& app, Options& options, Target& target) {
  app.add_option_function<std::string>("--preset", [](const std::string&) {},
                                       "Named bundle of option values, applied before --config and the other "
                                       "options (" + EnumChoices<Preset>() + "; docs/configuration.md)")
      ->default_str(EnumToString(kDefaultPreset));
  if (!Invoked(app)) return kDefaultPreset;
  const std::string flag = FindArgument(Argc(), Argv(), "--preset");
  Preset preset = flag.empty() ? kDefaultPreset : EnumFromString<Preset>(flag, "--preset");
  ApplyPreset(preset, target);
  AddConfigOption(app, options, [&](const std::string& name, const std::string& where) {
    const Preset from_file = EnumFromString<Preset>(name, where);
    if (!flag.empty()) return;  // --preset wins over the file's
    preset = from_file;
    ApplyPreset(preset, target);
  });
  return preset;
}

// The sequence job's own options (run and fuse-depth): which frames, the map file, resume, the
// evaluation's tolerance (run_command.cc).
void AddJobOptions(CLI::App& app, RunOptions& options);
// The map's options every mapping command takes (run, demo, fuse-depth): TSDF, mesh, ESDF, origin,
// threads and memory (run_command.cc).
void AddMapOptions(CLI::App& app, MapperOptions& options);
// run's and demo's: the stereo options, then AddMapOptions.
void AddMapperOptions(CLI::App& app, MapperOptions& options);

// The figures a user looks for first in a run's metrics.json, and the files written (run_command.cc).
void LogRunSummary(const nlohmann::json& metrics, const std::string& out);

// --map-origin X,Y,Z: a fixed map origin (mapper.origin) instead of the automatic one.
inline void AddMapOriginOption(CLI::App& app, MapOriginOptions& origin) {
  app.add_option_function<std::vector<double>>(
         "--map-origin", [&origin](const std::vector<double>& xyz) { origin = {false, xyz[0], xyz[1], xyz[2]}; },
         "World X,Y,Z of the map's (0, 0, 0), metres: a global shift for surveys far from the world origin. "
         "Default: zero, or the first camera's position in whole blocks when it lies over 1 km out")
      ->expected(3)
      ->delimiter(',');
}

// An option taking one of an enum's names, listed in --help.
template <typename E>
CLI::Option* AddEnumOption(CLI::App& app, const std::string& flag, E& value, const std::string& description) {
  return app
      .add_option_function<std::string>(
          flag, [&value, flag](const std::string& text) { value = ::confmap::EnumFromString<E>(text, flag); },
          description + " (" + ::confmap::EnumChoices<E>() + ")")
      ->default_str(::confmap::EnumToString(value));
}

}  // namespace confmap::cli

#define CONFMAP_REGISTER_COMMAND(ident, name, description, setup) \
  static ::confmap::cli::CommandRegistrar ident##_registrar(name, description, setup)
