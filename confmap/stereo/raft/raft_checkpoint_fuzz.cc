// Fuzz target: the RAFT-Stereo checkpoint reader (PyTorch zip container and its state-dict pickle).
#include "confmap/stereo/raft/raft_network.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.pth");
  confmap::fuzzing::Refusable([&] { confmap::raft::LoadCheckpoint(path); });
  return 0;
}
