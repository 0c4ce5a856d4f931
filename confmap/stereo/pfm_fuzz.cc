// Fuzz target: the PFM reader (disparity ground truth of the stereo suites).
#include "confmap/stereo/pfm.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.pfm");
  confmap::fuzzing::Refusable([&] { confmap::ReadPfm(path); });
  return 0;
}
