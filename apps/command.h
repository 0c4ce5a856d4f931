// The `confmap` command line: each subcommand lives in its own `<name>_command.cc`, registers
// itself with CONFMAP_REGISTER_COMMAND, and is a thin shell over library calls. Subcommands
// throw confmap::Error for bad input; main prints `confmap: error: <message>` and exits 1.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "confmap/core/options.h"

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

// Options come from defaults, then the `--config` YAML file, then the command line. Subcommand
// setup runs before parsing, so the file is loaded here when this subcommand is the one invoked;
// the CLI options bound afterwards start from the file's values and override them.
template <typename Options>
void AddConfigOption(CLI::App& app, Options& options) {
  // The value was read from argv above; the option is declared so that parsing accepts it.
  app.add_option_function<std::string>("--config", [](const std::string&) {},
                                       "YAML file of options (keys as in the echoed config.yaml); "
                                       "command-line options override it");
  bool invoked = false;
  for (int i = 1; i < Argc(); ++i)
    if (app.get_name() == Argv()[i]) invoked = true;
  const std::string path = ::confmap::FindConfigArgument(Argc(), Argv());
  if (invoked && !path.empty()) ::confmap::LoadOptionsFile(path, options);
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
