// Fuzz target: the map file reader (any byte, any length: an error naming the file, never a crash).
#include "confmap/io/map_file.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.cmap");
  confmap::fuzzing::Refusable([&] { confmap::LoadMap(path); });
  return 0;
}
