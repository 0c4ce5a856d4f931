#include <algorithm>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "apps/command.h"
#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"

namespace confmap::cli {

std::vector<CommandInfo>& Registry() {
  static std::vector<CommandInfo> registry;
  return registry;
}

namespace {
int g_argc = 0;
const char* const* g_argv = nullptr;
}  // namespace

int Argc() { return g_argc; }
const char* const* Argv() { return g_argv; }

}  // namespace confmap::cli

int main(int argc, char** argv) {
  using namespace confmap::cli;
  g_argc = argc;
  g_argv = argv;
  confmap::RemoveTemporariesOnSignal();
  CLI::App app{"confmap: uncertainty-aware 3-D mapping with stereo cameras on underwater robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "confmap 0.1.0");
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Log debug messages");

  auto& registry = Registry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::function<void()> run;
  try {
    for (const auto& command : registry) {
      CLI::App* sub = app.add_subcommand(command.name, command.description);
      auto action = std::make_shared<std::function<void()>>(command.setup(*sub));
      sub->callback([&run, action] { run = *action; });
    }
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "confmap: error: %s (see --help)\n", e.what());
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  } catch (const std::exception& e) {  // confmap::Error, and anything a library lets escape
    std::fprintf(stderr, "confmap: error: %s\n", e.what());
    return 1;
  }
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  try {
    if (run) run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "confmap: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
