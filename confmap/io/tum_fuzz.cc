// Fuzz target: TUM files. The first byte picks the reader: even a trajectory (groundtruth.txt,
// --poses), odd a `t filename` list (depth.txt, rgb.txt); the rest is the file.
#include "confmap/io/tum.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string path = confmap::fuzzing::WriteInput(data + 1, size - 1, "input.txt");
  if (data[0] % 2 == 0)
    confmap::fuzzing::Refusable([&] { confmap::ReadTumTrajectory(path); });
  else
    confmap::fuzzing::Refusable([&] { confmap::ReadTumFileList(path); });
  return 0;
}
