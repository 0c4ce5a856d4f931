// Fuzz target: the EuRoC/ASL folder reader. A valid two-frame data set is written once; the first
// byte picks which of its five text files the rest of the input replaces (both cameras' data.csv
// and sensor.yaml, the ground-truth CSV), the other four keep their valid content.
#include <filesystem>
#include <fstream>

#include "confmap/io/euroc.h"
#include "tests/fuzz/fuzz.h"

namespace {

constexpr const char* kSensor =
    "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"
    "rate_hz: 20\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [50, 50, 32, 24]\n"
    "distortion_model: radial-tangential\ndistortion_coefficients: [0, 0, 0, 0]\n";
constexpr const char* kSensorRight =
    "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0.1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"
    "rate_hz: 20\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [50, 50, 32, 24]\n"
    "distortion_model: radial-tangential\ndistortion_coefficients: [0, 0, 0, 0]\n";
constexpr const char* kFrames = "#timestamp [ns],filename\n1000000000,1000000000.png\n1050000000,1050000000.png\n";
constexpr const char* kGroundTruth =
    "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n"
    "900000000,0,0,0,1,0,0,0\n1100000000,0.1,0,0,1,0,0,0\n";

const char* const kFiles[] = {"mav0/cam0/data.csv", "mav0/cam1/data.csv", "mav0/cam0/sensor.yaml",
                              "mav0/cam1/sensor.yaml", "mav0/state_groundtruth_estimate0/data.csv"};
const char* const kValid[] = {kFrames, kFrames, kSensor, kSensorRight, kGroundTruth};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  namespace fs = std::filesystem;
  const fs::path root = fs::path(confmap::fuzzing::ScratchDir()) / "euroc";
  const int replaced = data[0] % 5;
  for (int i = 0; i < 5; ++i) {
    const fs::path file = root / kFiles[i];
    fs::create_directories(file.parent_path());
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (i == replaced)
      out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    else
      out << kValid[i];
  }
  confmap::fuzzing::Refusable([&] { confmap::ReadEuroc(root.string()); });
  return 0;
}
