// Fuzz target: the options YAML of `confmap run --config` (every Mapper, stereo, TSDF, mesh and
// ESDF field), loaded and then checked as the run checks it.
#include "confmap/core/options.h"
#include "confmap/jobs/dataset_run.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = confmap::fuzzing::WriteInput(data, size, "input.yaml");
  confmap::fuzzing::Refusable([&] {
    confmap::RunOptions options;
    confmap::LoadOptionsFile(path, options);
    options.Validate();
  });
  return 0;
}
