// Fuzz target: stereo calibrations (Kalibr camchain YAML, OpenCV FileStorage YAML or XML). The
// first byte picks the suffix, even .yaml and odd .xml, which steers OpenCV's parser; the rest is the file.
#include "confmap/stereo/calibration.h"
#include "tests/fuzz/fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string path = confmap::fuzzing::WriteInput(data + 1, size - 1, data[0] % 2 ? "input.xml" : "input.yaml");
  confmap::fuzzing::Refusable([&] { confmap::LoadStereoCalibration(path); });
  return 0;
}
