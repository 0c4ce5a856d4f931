#include "confmap/io/euroc.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <spdlog/fmt/fmt.h>
#include <unistd.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

// A two-frame EuRoC folder with a rectified 64×48 rig 10 cm wide, as EuRoC lays it out; each test
// breaks one field of it.
class EurocFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            fmt::format("confmap_euroc_{}_{}", ::getpid(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    for (const char* cam : {"cam0", "cam1"}) {
      fs::create_directories(root_ / "mav0" / cam / "data");
      Sensor(cam, cam == std::string("cam0") ? "0.0" : "0.1");
      Write(fmt::format("mav0/{}/data.csv", cam), "#timestamp [ns],filename\n1000000000,a.png\n1100000000,b.png\n");
    }
    fs::create_directories(root_ / "mav0/state_groundtruth_estimate0");
    Write("mav0/state_groundtruth_estimate0/data.csv",
          "#t,px,py,pz,qw,qx,qy,qz\n1000000000,0,0,1,1,0,0,0\n1100000000,0.1,0,1,1,0,0,0\n");
  }
  void TearDown() override { fs::remove_all(root_); }

  void Write(const std::string& relative, const std::string& text) { std::ofstream(root_ / relative) << text; }
  void Sensor(const std::string& cam, const std::string& x, const std::string& resolution = "[64, 48]",
              const std::string& intrinsics = "[50, 50, 31.5, 23.5]") {
    Write("mav0/" + cam + "/sensor.yaml",
          "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, " + x +
              ", 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\nresolution: " + resolution +
              "\ncamera_model: pinhole\nintrinsics: " + intrinsics +
              "\ndistortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n");
  }
  std::string ErrorOf() const {
    try {
      ReadEuroc(root_.string());
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path root_;
};

TEST_F(EurocFolder, ReadsTheRigFramesAndBodyPoses) {
  const EurocDataset d = ReadEuroc(root_.string());
  ASSERT_EQ(d.frames.size(), 2u);
  EXPECT_EQ(d.frames[1].stamp_ns, 1100000000);
  EXPECT_NEAR(d.calibration.T[0], -0.1, 1e-12);  // cam1 0.1 m along cam0's x
  ASSERT_TRUE(d.calibration.T_cam0_imu.has_value());
  ASSERT_EQ(d.ground_truth_body.size(), 2u);
  EXPECT_NEAR(d.ground_truth_body[1].time, 1.1, 1e-12);
  EXPECT_NEAR(d.ground_truth_body[1].T_world_frame.translation().x(), 0.1, 1e-12);
}

TEST_F(EurocFolder, TimestampsAreDigitsOnly) {
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n1000000000abc,a.png\n");
  EXPECT_NE(ErrorOf().find("cam0/data.csv:2: timestamp is not a non-negative 64-bit integer"), std::string::npos) << ErrorOf();
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n1e9,a.png\n");
  EXPECT_NE(ErrorOf().find("cam0/data.csv:2: timestamp"), std::string::npos) << ErrorOf();
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n-9223372036854775808,a.png\n");
  EXPECT_NE(ErrorOf().find("cam0/data.csv:2: timestamp"), std::string::npos) << ErrorOf();
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n9223372036854775808,a.png\n");  // INT64_MAX + 1
  EXPECT_NE(ErrorOf().find("cam0/data.csv:2: timestamp"), std::string::npos) << ErrorOf();
  // EuRoC's own stamps have 19 digits.
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n1403715273262142976,a.png\n");
  Write("mav0/cam1/data.csv", "#timestamp [ns],filename\n1403715273262142976,a.png\n");
  Write("mav0/state_groundtruth_estimate0/data.csv", "#t\n1403715273262142976,0,0,1,1,0,0,0\n");
  EXPECT_EQ(ErrorOf(), "no error");
}

// A row repeated whole would fuse one image twice: it is dropped, the frame kept once. Two images
// at one stamp are refused naming both lines. Control: the folder as written reads its 2 frames.
TEST_F(EurocFolder, ARepeatedRowIsFusedOnceAndTwoImagesAtOneStampAreRefused) {
  ASSERT_EQ(ReadEuroc(root_.string()).frames.size(), 2u);
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n1000000000,a.png\n1100000000,b.png\n1000000000,a.png\n");
  const EurocDataset d = ReadEuroc(root_.string());
  ASSERT_EQ(d.frames.size(), 2u);
  EXPECT_EQ(d.frames[0].stamp_ns, 1000000000);
  EXPECT_EQ(d.frames[1].stamp_ns, 1100000000);
  Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n1000000000,a.png\n1100000000,b.png\n1000000000,c.png\n");
  EXPECT_NE(ErrorOf().find("cam0/data.csv:4: stamp 1000000000 is also line 2's, with another image (a.png and c.png)"),
            std::string::npos)
      << ErrorOf();
}

TEST_F(EurocFolder, GroundTruthMustBeFinite) {
  Write("mav0/state_groundtruth_estimate0/data.csv", "#t\n1000000000,nan,0,1,1,0,0,0\n");
  EXPECT_NE(ErrorOf().find("data.csv:2: 'nan' is not a finite number"), std::string::npos) << ErrorOf();
  Write("mav0/state_groundtruth_estimate0/data.csv", "#t\ninf,0,0,1,1,0,0,0\n");
  EXPECT_NE(ErrorOf().find("data.csv:2: timestamp"), std::string::npos) << ErrorOf();
}

TEST_F(EurocFolder, SensorFieldsAreCheckedNamingTheFile) {
  Sensor("cam0", "0.0", "[.nan, 48]");
  EXPECT_NE(ErrorOf().find("cam0/sensor.yaml: resolution: '.nan' is not a finite number"), std::string::npos) << ErrorOf();
  Sensor("cam0", "0.0", "[1e12, 48]");
  EXPECT_NE(ErrorOf().find("cam0/sensor.yaml: resolution: expected two whole numbers"), std::string::npos) << ErrorOf();
  Sensor("cam0", "0.0", "[64, 48]", "[-50, 50, 31.5, 23.5]");
  EXPECT_NE(ErrorOf().find("cam0/sensor.yaml: intrinsics: expected positive focal lengths"), std::string::npos)
      << ErrorOf();
  Sensor("cam0", "0.0");
  Sensor("cam1", "0.0");  // both cameras in one place: no baseline
  EXPECT_NE(ErrorOf().find("the baseline must be non-zero"), std::string::npos) << ErrorOf();
  Sensor("cam1", "0.1");
  Write("mav0/cam0/sensor.yaml", "just a scalar\n");
  EXPECT_NE(ErrorOf().find("cam0/sensor.yaml: expected a map of sensor fields"), std::string::npos) << ErrorOf();
}

}  // namespace
}  // namespace confmap
