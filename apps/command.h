// The `confmap` command line: each subcommand lives in its own `<name>_command.cc`, registers
// itself with CONFMAP_REGISTER_COMMAND, and is a thin shell over library calls. Subcommands
// throw confmap::Error for bad input; main prints `confmap: error: <message>` and exits 1.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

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

}  // namespace confmap::cli

#define CONFMAP_REGISTER_COMMAND(ident, name, description, setup) \
  static ::confmap::cli::CommandRegistrar ident##_registrar(name, description, setup)
