// Running the `confmap` executable from tests: exit code and everything it printed.
#pragma once

#include <string>

namespace confmap::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `binary args` through the shell, capturing output.
CommandResult RunCommand(const std::string& binary, const std::string& args);

std::string ReadFile(const std::string& path);

// A fresh, empty folder under the system temp directory, private to this process.
std::string FreshTempDir(const std::string& name);

}  // namespace confmap::testing
