// Fuzz target: the PLY mesh reader (ASCII and binary; eval-mesh reads ground truth with it).
#include "confmap/io/ply.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.ply");
  confmap::fuzzing::Refusable([&] { confmap::ReadPlyMesh(path); });
  return 0;
}
