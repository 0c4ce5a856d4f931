#include "confmap/stereo/calibration.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <spdlog/fmt/fmt.h>

#include "confmap/core/error.h"
#include "tests/support/real_data.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

class CalibrationFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("confmap_calib_{}_{}", ::getpid(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Throws and returns the message.
  static std::string ErrorOf(const std::string& path) {
    try {
      LoadStereoCalibration(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
};

// A Kalibr camchain with cam1 11 cm to the right of cam0 and rotated by a small known rotation.
std::string Kalibr(const std::string& model, const std::string& cam1_extra = "", bool with_transform = true,
                   const cv::Matx33d& R = cv::Matx33d::eye()) {
  std::string transform;
  if (with_transform)
    transform = fmt::format(
        "  T_cn_cnm1:\n  - [{:.17g}, {:.17g}, {:.17g}, -0.11]\n  - [{:.17g}, {:.17g}, {:.17g}, 0.0004]\n"
        "  - [{:.17g}, {:.17g}, {:.17g}, -0.0008]\n  - [0.0, 0.0, 0.0, 1.0]\n",
        R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  return fmt::format(
      "cam0:\n  camera_model: pinhole\n  intrinsics: [458.654, 457.296, 367.215, 248.375]\n"
      "  distortion_model: {0}\n  distortion_coeffs: [-0.2834, 0.0739, 0.00019, 1.76e-05]\n"
      "  resolution: [752, 480]\n  rostopic: /cam0/image_raw\n"
      "cam1:\n{1}  camera_model: pinhole\n  intrinsics: [457.587, 456.134, 379.999, 255.238]\n"
      "  distortion_model: {0}\n  distortion_coeffs: [-0.2837, 0.0745, -0.0001, -3.55e-05]\n"
      "  resolution: [752, 480]\n{2}",
      model, transform, cam1_extra);
}

cv::Matx33d SmallRotation() {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), R);
  return R;
}

TEST_F(CalibrationFiles, ReadsKalibrRadtan) {
  const cv::Matx33d R = SmallRotation();
  const StereoCalibration c = LoadStereoCalibration(Write("camchain.yaml", Kalibr("radtan", "", true, R)));
  EXPECT_EQ(c.cam0.model, DistortionModel::kRadtan);
  EXPECT_DOUBLE_EQ(c.cam0.K(0, 0), 458.654);
  EXPECT_DOUBLE_EQ(c.cam0.K(1, 1), 457.296);
  EXPECT_DOUBLE_EQ(c.cam0.K(0, 2), 367.215);
  EXPECT_DOUBLE_EQ(c.cam1.K(1, 2), 255.238);
  ASSERT_EQ(c.cam1.distortion.size(), 4u);
  EXPECT_DOUBLE_EQ(c.cam1.distortion[3], -3.55e-05);
  EXPECT_EQ(c.cam0.size, cv::Size(752, 480));
  EXPECT_LT(cv::norm(c.R - R, cv::NORM_INF), 1e-12);
  EXPECT_DOUBLE_EQ(c.T[0], -0.11);
  EXPECT_DOUBLE_EQ(c.T[2], -0.0008);
}

TEST_F(CalibrationFiles, ReadsKalibrEquidistant) {
  const StereoCalibration c = LoadStereoCalibration(Write("camchain.yaml", Kalibr("equidistant")));
  EXPECT_EQ(c.cam0.model, DistortionModel::kEquidistant);
  EXPECT_EQ(c.cam1.model, DistortionModel::kEquidistant);
}

TEST_F(CalibrationFiles, KalibrErrorsNameFileAndField) {
  const std::string unknown = Write("a.yaml", Kalibr("kannala"));
  EXPECT_NE(ErrorOf(unknown).find("a.yaml: cam0.distortion_model"), std::string::npos) << ErrorOf(unknown);
  const std::string no_transform = Write("b.yaml", Kalibr("radtan", "", false));
  EXPECT_NE(ErrorOf(no_transform).find("b.yaml: cam1.T_cn_cnm1"), std::string::npos) << ErrorOf(no_transform);
  std::string text = Kalibr("radtan");
  const std::string line = "  intrinsics: [458.654, 457.296, 367.215, 248.375]\n";
  text.replace(text.find(line), line.size(), "");
  const std::string no_intrinsics = Write("c.yaml", text);
  EXPECT_NE(ErrorOf(no_intrinsics).find("c.yaml: cam0.intrinsics: missing"), std::string::npos)
      << ErrorOf(no_intrinsics);
  cv::Matx33d scaled = SmallRotation() * 1.1;
  const std::string not_rotation = Write("d.yaml", Kalibr("radtan", "", true, scaled));
  EXPECT_NE(ErrorOf(not_rotation).find("not a rotation"), std::string::npos) << ErrorOf(not_rotation);
  EXPECT_NE(ErrorOf(not_rotation).find("d.yaml"), std::string::npos);
  EXPECT_NE(ErrorOf((dir_ / "missing.yaml").string()).find("missing.yaml: cannot open"), std::string::npos);
}

TEST_F(CalibrationFiles, OpenCvYamlAndXmlRoundTrip) {
  StereoCalibration c;
  c.cam0.K = cv::Matx33d(700, 0, 320, 0, 701, 240, 0, 0, 1);
  c.cam0.distortion = {0.1, -0.2, 0.001, 0.002, 0.05};
  c.cam1 = c.cam0;
  c.cam1.K(0, 2) = 330;
  c.cam0.size = c.cam1.size = cv::Size(640, 480);
  c.R = SmallRotation();
  c.T = cv::Vec3d(-0.12, 0.001, 0.002);
  for (const char* name : {"stereo.yml", "stereo.xml"}) {
    const std::string path = (dir_ / name).string();
    SaveStereoCalibration(path, c);
    const StereoCalibration back = LoadStereoCalibration(path);
    EXPECT_LT(cv::norm(back.cam0.K - c.cam0.K, cv::NORM_INF), 1e-12) << name;
    EXPECT_DOUBLE_EQ(back.cam1.K(0, 2), 330) << name;
    EXPECT_EQ(back.cam1.distortion, c.cam1.distortion) << name;
    EXPECT_LT(cv::norm(back.R - c.R, cv::NORM_INF), 1e-12) << name;
    EXPECT_LT(cv::norm(back.T - c.T), 1e-12) << name;
    EXPECT_EQ(back.cam0.size, cv::Size(640, 480)) << name;
  }
}

TEST_F(CalibrationFiles, OpenCvSampleNamesAndErrors) {
  // OpenCV's stereo_calib sample writes M1/M2 for the camera matrices.
  const std::string sample = Write("intr.yml",
                                   "%YAML:1.0\n"
                                   "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 534.8, 0., 335.7, 0., 534.8, 240.7, 0., 0., 1. ]\n"
                                   "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0.29, -1.03, 0., 0., 0. ]\n"
                                   "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 534.8, 0., 334.6, 0., 534.8, 242.1, 0., 0., 1. ]\n"
                                   "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.17, -0.11, 0., 0., 0. ]\n"
                                   "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
                                   "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -3.33, 0.04, -0.01 ]\n");
  const StereoCalibration c = LoadStereoCalibration(sample);
  EXPECT_DOUBLE_EQ(c.cam1.K(0, 2), 334.6);
  EXPECT_DOUBLE_EQ(c.T[0], -3.33);
  EXPECT_TRUE(c.cam0.size.empty());

  // The intrinsics file OpenCV's sample data ship lacks the extrinsics.
  const std::string intrinsics_only = std::string(CONFMAP_OPENCV_SAMPLES_DIR) + "/intrinsics.yml";
  if (fs::exists(intrinsics_only)) {
    EXPECT_NE(ErrorOf(intrinsics_only).find("intrinsics.yml: R: missing"), std::string::npos) << ErrorOf(intrinsics_only);
  }

  const std::string bad_r = Write("badr.yml",
                                  "%YAML:1.0\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
                                  "D1: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n"
                                  "K2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
                                  "D2: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n"
                                  "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0.5, 0., 0., 1., 0., 0., 0., 1. ]\n"
                                  "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.1, 0., 0. ]\n");
  EXPECT_NE(ErrorOf(bad_r).find("badr.yml: R: not a rotation"), std::string::npos) << ErrorOf(bad_r);
  const std::string bad_t = Write("badt.xml",
                                  "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
                                  "<K1 type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols><dt>d</dt><data>500. 0. 320. 0. 500. 240. 0. 0. 1.</data></K1>\n"
                                  "<D1 type_id=\"opencv-matrix\"><rows>1</rows><cols>4</cols><dt>d</dt><data>0. 0. 0. 0.</data></D1>\n"
                                  "<K2 type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols><dt>d</dt><data>500. 0. 320. 0. 500. 240. 0. 0. 1.</data></K2>\n"
                                  "<D2 type_id=\"opencv-matrix\"><rows>1</rows><cols>4</cols><dt>d</dt><data>0. 0. 0. 0.</data></D2>\n"
                                  "<R type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols><dt>d</dt><data>1. 0. 0. 0. 1. 0. 0. 0. 1.</data></R>\n"
                                  "<T type_id=\"opencv-matrix\"><rows>2</rows><cols>1</cols><dt>d</dt><data>-0.1 0.</data></T>\n"
                                  "</opencv_storage>\n");
  EXPECT_NE(ErrorOf(bad_t).find("badt.xml: T: expected 3x1"), std::string::npos) << ErrorOf(bad_t);
  // OpenCV 4.6's XML parser crashes on some files holding NUL bytes (the fuzz corpus keeps one):
  // they are refused before it runs.
  const char with_nul[] = "<?xml version=\n\0\0\0<opencv_storage>\n</opencv_storage>\n";
  const std::string nul = Write("nul.xml", std::string(with_nul, sizeof(with_nul) - 1));
  EXPECT_NE(ErrorOf(nul).find("nul.xml: not a text file (NUL byte at offset 15)"), std::string::npos) << ErrorOf(nul);
}

// OpenVINS writes Kalibr's layout behind an OpenCV `%YAML:1.0` line, with T_imu_cam (the inverse
// of Kalibr's T_cam_imu) and mostly no T_cn_cnm1. Baselines are the rigs' published ones.
TEST(RealCalibrationFiles, ReadsOpenVinsKalibrFiles) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains");
  const struct {
    const char* rig;
    double baseline, tolerance;  // metres
    DistortionModel model;
  } rigs[] = {
      {"euroc_mav", 0.110, 0.002, DistortionModel::kRadtan},       // EuRoC VI-sensor: 11 cm
      {"tum_vi", 0.101, 0.003, DistortionModel::kEquidistant},     // TUM-VI: about 10 cm
      {"rs_t265", 0.064, 0.002, DistortionModel::kEquidistant},    // RealSense T265: 64 mm
  };
  for (const auto& r : rigs) {
    const std::string path = testing::RealDataPath(fmt::format("kalibr_camchains/openvins_{}_kalibr_imucam_chain.yaml", r.rig));
    StereoCalibration c;
    ASSERT_NO_THROW(c = LoadStereoCalibration(path)) << path;
    EXPECT_NEAR(cv::norm(c.T), r.baseline, r.tolerance) << r.rig;
    EXPECT_EQ(c.cam0.model, r.model) << r.rig;
    EXPECT_TRUE(c.T_cam0_imu.has_value()) << r.rig;
  }
  // The remaining rigs read too, each with a plausible baseline.
  for (const char* rig : {"kaist", "uzhfpv_indoor"}) {
    const std::string path = testing::RealDataPath(fmt::format("kalibr_camchains/openvins_{}_kalibr_imucam_chain.yaml", rig));
    StereoCalibration c;
    ASSERT_NO_THROW(c = LoadStereoCalibration(path)) << path;
    EXPECT_GT(cv::norm(c.T), 0.02) << rig;
    EXPECT_LT(cv::norm(c.T), 1.0) << rig;
  }
  // The D455 file describes one camera: not a stereo rig, and the message says so.
  try {
    LoadStereoCalibration(testing::RealDataPath("kalibr_camchains/openvins_rs_d455_kalibr_imucam_chain.yaml"));
    ADD_FAILURE() << "a one-camera file was taken as a stereo rig";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("d455_kalibr_imucam_chain.yaml: cam1: missing"), std::string::npos) << e.what();
  }
}

// The OpenVINS EuRoC file holds EuRoC's own T_BS as T_imu_cam: read back, T_cam0_imu⁻¹ must be
// those numbers, and the rig it implies must match the one Kalibr's own camchain states.
TEST(RealCalibrationFiles, OpenVinsImuTransformsAreEurocBodyTransforms) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains");
  const StereoCalibration c =
      LoadStereoCalibration(testing::RealDataPath("kalibr_camchains/openvins_euroc_mav_kalibr_imucam_chain.yaml"));
  ASSERT_TRUE(c.T_cam0_imu.has_value());
  // EuRoC V1_01 cam0 sensor.yaml T_BS, first row and translation.
  const Eigen::Matrix4d T_BS = c.T_cam0_imu->inverse().matrix();
  EXPECT_NEAR(T_BS(0, 0), 0.0148655429818, 1e-9);
  EXPECT_NEAR(T_BS(0, 1), -0.999880929698, 1e-9);
  EXPECT_NEAR(T_BS(0, 3), -0.0216401454975, 1e-9);
  EXPECT_NEAR(T_BS(1, 3), -0.064676986768, 1e-9);
  EXPECT_NEAR(T_BS(2, 3), 0.00981073058949, 1e-9);
  // cam1 sits 11 cm along cam0's +x, as Kalibr's camchain of the same sensor says (T_x = −0.110).
  EXPECT_NEAR(c.T[0], -0.110, 0.001);
  EXPECT_LT(std::abs(c.T[1]), 0.002);
  EXPECT_LT(std::abs(c.T[2]), 0.002);
}

// Kalibr's own camchain states both T_cn_cnm1 and each camera's T_cam_imu. Deriving cam1's pose
// from the two T_cam_imu (the file with T_cn_cnm1 removed) must give Kalibr's T_cn_cnm1.
TEST(RealCalibrationFiles, KalibrCamImuChainAgreesWithTcnCnm1) {
  CONFMAP_REQUIRE_REAL_DATA("kalibr_camchains/voxblox_euroc_camchain.yaml");
  const std::string path = testing::RealDataPath("kalibr_camchains/voxblox_euroc_camchain.yaml");
  const StereoCalibration stated = LoadStereoCalibration(path);
  EXPECT_EQ(stated.cam0.model, DistortionModel::kEquidistant);
  EXPECT_NEAR(cv::norm(stated.T), 0.1101, 0.0001);
  ASSERT_TRUE(stated.T_cam0_imu.has_value());

  std::ifstream in(path);
  std::stringstream without;
  std::string line;
  int skip = 0;
  while (std::getline(in, line)) {
    if (line.find("T_cn_cnm1:") != std::string::npos) skip = 5;  // the key and its 4 rows
    if (skip > 0) {
      --skip;
      continue;
    }
    without << line << "\n";
  }
  const fs::path dir = fs::temp_directory_path() / fmt::format("confmap_calib_real_{}", ::getpid());
  fs::create_directories(dir);
  const std::string copy = (dir / "camchain_no_tcn.yaml").string();
  std::ofstream(copy) << without.str();
  const StereoCalibration derived = LoadStereoCalibration(copy);
  fs::remove_all(dir);
  EXPECT_LT(cv::norm(derived.R - stated.R, cv::NORM_INF), 1e-4);
  EXPECT_LT(cv::norm(derived.T - stated.T), 1e-4);
}

TEST_F(CalibrationFiles, YamlDirectiveLineDoesNotHideKalibr) {
  const StereoCalibration c = LoadStereoCalibration(Write("ov.yaml", "%YAML:1.0 # OpenCV header\n\n" + Kalibr("radtan")));
  EXPECT_DOUBLE_EQ(c.T[0], -0.11);
  EXPECT_FALSE(c.T_cam0_imu.has_value());
}

}  // namespace
}  // namespace confmap
