// Fuzz target: the NPY reader (reference tensors, the Python side's arrays).
#include "confmap/core/npy.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.npy");
  confmap::fuzzing::Refusable([&] { confmap::ReadNpy(path); });
  return 0;
}
