#include "tests/fuzz/fuzz.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace confmap::fuzzing {

const std::string& ScratchDir() {
  static const std::string dir = [] {
    const auto path = std::filesystem::temp_directory_path() / ("confmap_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path.string();
  }();
  return dir;
}

std::string WriteInput(const uint8_t* data, std::size_t size, const std::string& name) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace confmap::fuzzing
