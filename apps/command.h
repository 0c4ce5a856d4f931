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

// Options come from defaults, then the `--config` YAML file, then the command line (commands
// without presets; those with one take AddPresetAndConfigOptions). Subcommand setup runs before
// parsing, so the file is loaded here when this subcommand is the one invoked; the CLI options
// bound afterwards start from the file's values and override them.
template <typename Options>
void AddConfigOption(CLI::App& app, Options& options) {
  // The value is read from argv here; the option is declared so that parsing accepts it.
  app.add_option_function<std::string>("--config", [](const std::string&) {},
                                       "YAML file of options (keys as in the echoed config.yaml); "
                                       "command-line options override it");
  const std::string path = ::confmap::FindArgument(Argc(), Argv(), "--config");
  if (Invoked(app) && !path.empty()) ::confmap::LoadOptionsFile(path, options);
}

// --preset and --config: the preset (the command line's, else the config file's `preset` key,
// else realtime) is applied to `target` first, then the file, then the command line's values
// (pipeline/presets.h, LoadWithPreset). Returns the preset applied, for the echo.
template <typename Options, typename Target>
Preset AddPresetAndConfigOptions(CLI::App& app, Options& options, Target& target) {
  app.add_option_function<std::string>("--preset", [](const std::string&) {},
                                       "Named bundle of option values, applied before --config and the other "
                                       "options (" + EnumChoices<Preset>() + "; docs/configuration.md)")
      ->default_str(EnumToString(kDefaultPreset));
  app.add_option_function<std::string>("--config", [](const std::string&) {},
                                       "YAML file of options (keys as in the echoed config.yaml); "
                                       "command-line options override it");
  if (!Invoked(app)) return kDefaultPreset;
  // Both were read from argv here, before CLI11 parses: the options bound after this start from
  // the preset's and the file's values, and the command line overrides them.
  const std::string flag = FindArgument(Argc(), Argv(), "--preset");
  const std::string path = FindArgument(Argc(), Argv(), "--config");
  std::optional<Preset> forced;
  if (!flag.empty()) forced = EnumFromString<Preset>(flag, "--preset");
  return LoadWithPreset(path.empty() ? YAML::Node() : LoadConfigYaml(path), path, forced, options, target);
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
