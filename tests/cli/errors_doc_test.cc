// docs/errors.md against the program: every row's input, written here, makes `confmap` print
// exactly the row's line, and the table and these cases name the same rejections.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "confmap/io/map_file.h"
#include "tests/support/cli.h"
#include "tests/support/map_file_bytes.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

const std::string kErrorPrefix = "confmap: error: ";
const std::string kEllipsis = " \xE2\x80\xA6";  // " …": the row gives how the message starts

struct DocumentedError {
  std::string message;  // after "confmap: error: ", {dir} for the case's folder
  bool prefix = false;  // the row ends in " …": the printed message only starts with `message`
};

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(' ');
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(' ') - first + 1);
}

bool Backticked(const std::string& s) { return s.size() >= 2 && s.front() == '`' && s.back() == '`'; }

// id → message of every table row of docs/errors.md whose first cell is a backticked id.
std::map<std::string, DocumentedError> ReadErrorsDoc() {
  const std::string path = std::string(CONFMAP_SOURCE_DIR) + "/docs/errors.md";
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::map<std::string, DocumentedError> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    for (std::string cell; std::getline(ss, cell, '|');) cells.push_back(Trim(cell));
    if (!cells.empty() && cells.back().empty()) cells.pop_back();  // spaces after the closing '|'
    // docs/errors.md keeps '|' out of its cells, so a row is exactly id, input and message.
    if (cells.size() != 3) {
      ADD_FAILURE() << "docs/errors.md: a row needs exactly the cells id, input, message: " << line;
      continue;
    }
    std::string id = cells[0], message = cells[2];
    DocumentedError row;
    if (message.size() > kEllipsis.size() &&
        message.compare(message.size() - kEllipsis.size(), kEllipsis.size(), kEllipsis) == 0) {
      row.prefix = true;
      message.erase(message.size() - kEllipsis.size());
    }
    if (!Backticked(id) || !Backticked(message)) {
      ADD_FAILURE() << "docs/errors.md: id and message must be in backticks: " << line;
      continue;
    }
    id = id.substr(1, id.size() - 2);
    row.message = message.substr(1, message.size() - 2);
    if (!std::regex_match(id, std::regex("[a-z0-9]+(-[a-z0-9]+)*")))
      ADD_FAILURE() << "docs/errors.md: id `" << id << "` is not kebab-case";
    if (row.message.find('`') != std::string::npos) ADD_FAILURE() << "docs/errors.md: a backtick inside " << line;
    if (!rows.emplace(id, row).second) ADD_FAILURE() << "docs/errors.md: id `" << id << "` appears twice";
  }
  return rows;
}

// ---- Writing the inputs ---------------------------------------------------------------------

void Write(const std::string& path, const std::string& bytes) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

// `text` with its first `from` replaced; a template that lost `from` fails the case instead of
// silently testing the unbroken input.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no '" << from << "' to replace in:\n" << text;
    return text;
  }
  return text.replace(at, from.size(), to);
}

std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// A 96x72 grey PNG. Every case fails before stereo matching, so only the size matters.
const std::string& Png() {
  static const std::string png = [] {
    std::vector<uchar> bytes;
    cv::imencode(".png", cv::Mat(72, 96, CV_8U, cv::Scalar(128)), bytes);
    return std::string(bytes.begin(), bytes.end());
  }();
  return png;
}

// The data set is written here rather than simulated, so that every stamp, pose and number in a
// documented message comes from this file: four 96x72 pairs 0.1 s apart from t = 1 s, an ideal
// rectified rig with a 0.1 m baseline, the body moving 0.1 m along x per frame.
const std::vector<std::string> kStamps = {"1000000000", "1100000000", "1200000000", "1300000000"};
const std::string kCsvHead = "#timestamp [ns],filename\n";
const std::string kGtHead = "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w,q_x,q_y,q_z\n";

std::string SensorYaml(const std::string& cam) {
  return std::string("%YAML:1.0\n---\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, ") +
         (cam == "cam0" ? "0.0" : "0.1") +
         ",\n         0.0, 1.0, 0.0, 0.0,\n         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n"
         "resolution: [96, 72]\ncamera_model: pinhole\nintrinsics: [48.0, 48.0, 47.5, 35.5]\n"
         "distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
}

std::string CameraCsv() {
  std::string csv = kCsvHead;
  for (const auto& s : kStamps) csv += s + "," + s + ".png\n";
  return csv;
}

std::string GroundTruthRows(std::size_t count) {
  const char* x[] = {"0.0", "0.1", "0.2", "0.3"};
  std::string rows;
  for (std::size_t i = 0; i < count; ++i) rows += kStamps[i] + "," + x[i] + ",0,0,1,0,0,0\n";
  return rows;
}

std::string GroundTruthPath(const std::string& d) { return d + "/ds/mav0/state_groundtruth_estimate0/data.csv"; }

void WriteDataset(const std::string& d) {
  for (const std::string cam : {"cam0", "cam1"}) {
    const std::string dir = d + "/ds/mav0/" + cam;
    Write(dir + "/sensor.yaml", SensorYaml(cam));
    Write(dir + "/data.csv", CameraCsv());
    for (const auto& s : kStamps) Write(dir + "/data/" + s + ".png", Png());
  }
  Write(GroundTruthPath(d), kGtHead + GroundTruthRows(4));
}

void BreakSensor(const std::string& d, const std::string& cam, const std::string& from, const std::string& to) {
  Write(d + "/ds/mav0/" + cam + "/sensor.yaml", Replace(SensorYaml(cam), from, to));
}

std::string Run(const std::string& d, const std::string& extra = "") {
  return "run --dataset " + d + "/ds " + extra + " --out " + d + "/out";
}

std::string FuseDepth(const std::string& d) {
  return "fuse-depth --tum " + d + "/tum --fx 500 --fy 500 --cx 320 --cy 240 --out " + d + "/out";
}

const std::string kPlyHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
const std::string kPlyBody = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

std::string EvalMesh(const std::string& d, const std::string& ply) {
  Write(d + "/mesh.ply", ply);
  return "eval-mesh --mesh " + d + "/mesh.ply --gt " + d + "/mesh.ply";
}

const std::string& kMapMeta = testing::kHandWrittenMapMeta;

std::string MapFile(const std::string& meta = kMapMeta, uint32_t version = 1) {
  return testing::HandWrittenMapFile(meta, version);
}

std::string Info(const std::string& d, const std::string& map) {
  Write(d + "/map.cmap", map);
  return "info --map " + d + "/map.cmap";
}

const std::string kKalibr =
    "cam0:\n  camera_model: pinhole\n  intrinsics: [48.0, 48.0, 47.5, 35.5]\n  distortion_model: radtan\n"
    "  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n  resolution: [96, 72]\n  T_cam_imu:\n"
    "  - [1.0, 0.0, 0.0, 0.0]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n"
    "cam1:\n  camera_model: pinhole\n  intrinsics: [48.0, 48.0, 47.5, 35.5]\n  distortion_model: radtan\n"
    "  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n  resolution: [96, 72]\n  T_cn_cnm1:\n"
    "  - [1.0, 0.0, 0.0, -0.1]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n";

std::string Kalibr(const std::string& d, const std::string& camchain) {
  WriteDataset(d);
  Write(d + "/camchain.yaml", camchain);
  return Run(d, "--calib " + d + "/camchain.yaml");
}

std::string OpenCvMatrix(const std::string& name, int rows, int cols, const std::string& data) {
  return name + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " + std::to_string(cols) +
         "\n   dt: d\n   data: [ " + data + " ]\n";
}

const std::string kK = "48., 0., 47.5, 0., 48., 35.5, 0., 0., 1.";
const std::string kOpenCv = "%YAML:1.0\n" + OpenCvMatrix("K1", 3, 3, kK) + OpenCvMatrix("D1", 1, 4, "0., 0., 0., 0.") +
                            OpenCvMatrix("K2", 3, 3, kK) + OpenCvMatrix("D2", 1, 4, "0., 0., 0., 0.") +
                            OpenCvMatrix("R", 3, 3, "1., 0., 0., 0., 1., 0., 0., 0., 1.") +
                            OpenCvMatrix("T", 3, 1, "-0.1, 0., 0.");

std::string OpenCv(const std::string& d, const std::string& file) {
  WriteDataset(d);
  Write(d + "/stereo.yaml", file);
  return Run(d, "--calib " + d + "/stereo.yaml");
}

std::string EvalStereo(const std::string& d, const std::string& pfm) {
  WriteDataset(d);
  Write(d + "/gt.pfm", pfm);
  return "eval-stereo --left " + d + "/ds/mav0/cam0/data/1000000000.png --right " + d +
         "/ds/mav0/cam1/data/1000000000.png --gt " + d + "/gt.pfm";
}

std::string Config(const std::string& d, const std::string& yaml) {
  WriteDataset(d);
  Write(d + "/config.yaml", yaml);
  return Run(d, "--config " + d + "/config.yaml");
}

// ---- The cases: one per row of docs/errors.md ------------------------------------------------

// Writes one bad input under `d`, a fresh folder of its own, and returns the CLI arguments.
using Case = std::function<std::string(const std::string& d)>;

const std::map<std::string, Case>& Cases() {
  static const std::map<std::string, Case> cases = {
      // Command line
      {"cli-run-no-dataset", [](const std::string& d) { return "run --out " + d + "/out"; }},
      {"cli-bag-and-dataset", [](const std::string& d) { WriteDataset(d); return Run(d, "--bag " + d + "/x.bag"); }},
      {"cli-out-inside-dataset",
       [](const std::string& d) {
         WriteDataset(d);
         return "run --dataset " + d + "/ds --out " + d + "/ds/out";
       }},
      {"cli-out-holds-dataset",
       [](const std::string& d) {
         WriteDataset(d);
         return "run --dataset " + d + "/ds --out " + d;
       }},
      {"cli-bag-option-with-dataset",
       [](const std::string& d) { WriteDataset(d); return Run(d, "--depth-topic /depth/image"); }},
      {"cli-bag-topic-with-dataset",
       [](const std::string& d) { WriteDataset(d); return Run(d, "--left-topic /l --right-topic /r"); }},
      {"cli-poses-with-tum",
       [](const std::string& d) {
         std::ofstream(d + "/cfg.yaml") << "poses: " << d << "/t.txt\n";
         return FuseDepth(d) + " --config " + d + "/cfg.yaml";
       }},
      {"cli-stereo-no-calib",
       [](const std::string& d) {
         WriteDataset(d);
         return "stereo --left " + d + "/ds/mav0/cam0/data/1000000000.png --right " + d +
                "/ds/mav0/cam1/data/1000000000.png --out " + d + "/out";
       }},

      {"cli-paper-no-weights", [](const std::string& d) { WriteDataset(d); return Run(d, "--preset paper"); }},
      {"view-folder-and-map", [](const std::string& d) { return "view " + d + "/run --map " + d + "/m.cmap"; }},
      {"view-map-no-out", [](const std::string& d) { return "view --map " + d + "/m.cmap"; }},
      {"view-not-a-run", [](const std::string& d) { return "view " + d; }},
      {"config-preset-name",
       [](const std::string& d) {
         WriteDataset(d);
         std::ofstream(d + "/cfg.yaml") << "preset: fastest\n";
         return Run(d, "--config " + d + "/cfg.yaml");
       }},
      {"config-preset-twice",
       [](const std::string& d) {
         WriteDataset(d);
         std::ofstream(d + "/cfg.yaml") << "preset: quality\nmax_frames: 2\npreset: realtime\n";
         return Run(d, "--config " + d + "/cfg.yaml");
       }},

      // EuRoC folder
      {"euroc-not-a-folder", [](const std::string& d) { return "run --dataset " + d + "/none --out " + d + "/out"; }},
      {"euroc-no-mav0", [](const std::string& d) { fs::create_directories(d + "/ds"); return Run(d); }},
      {"euroc-no-cam1",
       [](const std::string& d) {
         WriteDataset(d);
         fs::remove_all(d + "/ds/mav0/cam1");
         return Run(d);
       }},
      {"euroc-no-sensor-yaml",
       [](const std::string& d) { WriteDataset(d); fs::remove(d + "/ds/mav0/cam0/sensor.yaml"); return Run(d); }},
      {"euroc-csv-timestamp",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/ds/mav0/cam0/data.csv", kCsvHead + "1.0e9,1000000000.png\n");
         return Run(d);
       }},
      {"euroc-csv-stamp-twice",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/ds/mav0/cam0/data.csv", CameraCsv() + "1100000000,1200000000.png\n");
         return Run(d);
       }},
      {"euroc-unpaired",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/ds/mav0/cam1/data.csv", Replace(CameraCsv(), "1300000000,", "1305000000,"));
         return Run(d);
       }},
      {"euroc-image-size",
       [](const std::string& d) {
         WriteDataset(d);
         for (const std::string cam : {"cam0", "cam1"})
           BreakSensor(d, cam, "resolution: [96, 72]", "resolution: [128, 72]");
         return Run(d);
       }},

      {"euroc-image-header",
       [](const std::string& d) {
         WriteDataset(d);
         // A PNG signature and IHDR chunk that claim 30000×30000, and no image data: refused from
         // the header, before any decode (which would fail differently, as "cannot read image").
         std::string png("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\x75\x30\0\0\x75\x30\x08\0\0\0\0", 29);
         Write(d + "/ds/mav0/cam0/data/1000000000.png", png);
         return Run(d);
       }},

      // sensor.yaml
      {"sensor-yaml-syntax",
       [](const std::string& d) {
         WriteDataset(d);
         BreakSensor(d, "cam0", "camera_model: pinhole\n", "camera_model: pinhole\n  lens: wide\n");
         return Run(d);
       }},
      {"sensor-intrinsics-focal",
       [](const std::string& d) {
         WriteDataset(d);
         BreakSensor(d, "cam0", "intrinsics: [48.0", "intrinsics: [-48.0");
         return Run(d);
       }},
      {"sensor-resolution",
       [](const std::string& d) {
         WriteDataset(d);
         BreakSensor(d, "cam1", "resolution: [96, 72]", "resolution: [96.5, 72]");
         return Run(d);
       }},
      {"sensor-distortion-model",
       [](const std::string& d) {
         WriteDataset(d);
         BreakSensor(d, "cam0", "distortion_model: radial-tangential", "distortion_model: kannala-brandt");
         return Run(d);
       }},
      {"sensor-zero-baseline",
       [](const std::string& d) { WriteDataset(d); BreakSensor(d, "cam1", "0.0, 0.1,", "0.0, 0.0,"); return Run(d); }},
      {"sensor-vertical-rig",
       [](const std::string& d) {
         WriteDataset(d);
         BreakSensor(d, "cam1", "0.0, 0.1,\n         0.0, 1.0, 0.0, 0.0,", "0.0, 0.0,\n         0.0, 1.0, 0.0, 0.1,");
         return Run(d);
       }},

      // Ground truth
      {"gt-missing",
       [](const std::string& d) {
         WriteDataset(d);
         fs::remove_all(d + "/ds/mav0/state_groundtruth_estimate0");
         return Run(d);
       }},
      {"gt-quaternion",
       [](const std::string& d) {
         WriteDataset(d);
         Write(GroundTruthPath(d), kGtHead + "1000000000,0,0,0,1,1,0,0\n");
         return Run(d);
       }},
      {"gt-coverage",
       [](const std::string& d) {
         WriteDataset(d);
         Write(GroundTruthPath(d), kGtHead + GroundTruthRows(2));
         return Run(d);
       }},

      // TUM
      {"tum-no-file", [](const std::string& d) { WriteDataset(d); return Run(d, "--poses " + d + "/none.txt"); }},
      {"tum-bad-line",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/poses.txt", "# t tx ty tz qx qy qz qw\n1.0 0 0 0 0 0 1\n");
         return Run(d, "--poses " + d + "/poses.txt");
       }},
      {"tum-rgbd-no-depth-list",
       [](const std::string& d) { Write(d + "/tum/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n"); return FuseDepth(d); }},
      {"tum-rgbd-depth-8bit",
       [](const std::string& d) {
         Write(d + "/tum/depth.txt", "1.0 depth/1.png\n");
         Write(d + "/tum/groundtruth.txt", "1.0 0 0 0 0 0 0 1\n");
         Write(d + "/tum/depth/1.png", Png());
         return FuseDepth(d);
       }},

      // PLY
      {"ply-no-file",
       [](const std::string& d) { return "eval-mesh --mesh " + d + "/none.ply --gt " + d + "/none.ply"; }},
      {"ply-bad-count",
       [](const std::string& d) {
         return EvalMesh(d, Replace(kPlyHead, "element vertex 3", "element vertex -3") + kPlyBody);
       }},
      {"ply-face-index", [](const std::string& d) { return EvalMesh(d, kPlyHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"); }},
      {"ply-origin",
       [](const std::string& d) {
         return EvalMesh(d, Replace(kPlyHead, "format ascii 1.0\n", "format ascii 1.0\ncomment origin 1 nan 2\n") + kPlyBody);
       }},
      {"ply-gt-no-faces",
       [](const std::string& d) {
         Write(d + "/mesh.ply", kPlyHead + kPlyBody);
         Write(d + "/gt.ply", Replace(kPlyHead, "element face 1", "element face 0") + "0 0 0\n1 0 0\n0 1 0\n");
         return "eval-mesh --mesh " + d + "/mesh.ply --gt " + d + "/gt.ply";
       }},

      {"eval-mesh-km-triangle",
       [](const std::string& d) { return EvalMesh(d, kPlyHead + "0 0 0\n1000 0 0\n0 1000 0\n3 0 1 2\n"); }},
      {"eval-mesh-sample-spacing",
       [](const std::string& d) { return EvalMesh(d, kPlyHead + kPlyBody) + " --sample-spacing 1e-6"; }},

      // Map files
      {"map-no-file", [](const std::string& d) { return "info --map " + d + "/none.cmap"; }},
      {"map-not-a-map", [](const std::string& d) { return Info(d, "ply\nformat ascii 1.0\n"); }},
      {"map-version", [](const std::string& d) { return Info(d, MapFile(kMapMeta, 3)); }},
      {"map-header-frames", [](const std::string& d) { return Info(d, MapFile(kMapMeta + "frames: -5\n")); }},
      {"map-header-origin",
       [](const std::string& d) { return Info(d, MapFile(kMapMeta + "origin: {x: .nan, y: 0, z: 0}\n")); }},
      {"map-voxel-confidence",
       [](const std::string& d) { return Info(d, testing::HandWrittenMapFile(kMapMeta, 1, 1e30f)); }},
      {"map-block-checksum",
       [](const std::string& d) {
         std::string map = MapFile();
         map[map.size() - 20 - 4 - 10] ^= 1;  // a voxel byte: before the 20-byte end marker and the block's CRC
         Write(d + "/map.cmap", map);
         return "mesh --map " + d + "/map.cmap --out " + d + "/out";
       }},
      {"map-resume-grid",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/map.cmap", MapFile());
         return Run(d, "--resume " + d + "/map.cmap");
       }},
      {"map-resume-rule",
       [](const std::string& d) {
         WriteDataset(d);
         Write(d + "/map.cmap", MapFile());
         Write(d + "/cfg.yaml", "mapper:\n  tsdf:\n    voxels_per_side: 2\n");
         return Run(d, "--config " + d + "/cfg.yaml --weight-update accumulate --resume " + d + "/map.cmap");
       }},
      {"map-merge-copy",
       [](const std::string& d) {
         Write(d + "/a.cmap", MapFile());
         Write(d + "/b.cmap", MapFile());
         return "merge " + d + "/a.cmap " + d + "/b.cmap --out " + d + "/out.cmap";
       }},
      {"map-merge-twice",
       [](const std::string& d) {
         Write(d + "/a.cmap", MapFile());
         return "merge " + d + "/a.cmap " + d + "/a.cmap --out " + d + "/out.cmap";
       }},
      {"map-merge-over-input",
       [](const std::string& d) {
         Write(d + "/a.cmap", MapFile());
         Write(d + "/b.cmap", MapFile());
         return "merge " + d + "/a.cmap " + d + "/b.cmap --out " + d + "/a.cmap";
       }},
      {"map-merge-origin",
       [](const std::string& d) {
         Write(d + "/a.cmap", MapFile());
         Write(d + "/b.cmap", MapFile(kMapMeta + "origin: {x: 0.05, y: 0, z: 0}\n"));
         return "merge " + d + "/a.cmap " + d + "/b.cmap --out " + d + "/out.cmap";
       }},
      {"map-merge-grid",
       [](const std::string& d) {
         Write(d + "/a.cmap", MapFile());
         Write(d + "/b.cmap", MapFile(Replace(kMapMeta, "0.05", "0.1")));
         return "merge " + d + "/a.cmap " + d + "/b.cmap --out " + d + "/out.cmap";
       }},

      // Stereo calibration
      {"calib-no-file", [](const std::string& d) { WriteDataset(d); return Run(d, "--calib " + d + "/none.yaml"); }},
      {"calib-kalibr-one-camera",
       [](const std::string& d) { return Kalibr(d, kKalibr.substr(0, kKalibr.find("cam1:"))); }},
      {"calib-kalibr-no-extrinsics",
       [](const std::string& d) { return Kalibr(d, kKalibr.substr(0, kKalibr.find("  T_cn_cnm1:"))); }},
      {"calib-kalibr-right-of",
       [](const std::string& d) {
         return Kalibr(d, Replace(kKalibr, "- [1.0, 0.0, 0.0, -0.1]", "- [1.0, 0.0, 0.0, 0.1]"));
       }},
      {"calib-opencv-no-imu", [](const std::string& d) { return OpenCv(d, kOpenCv); }},
      {"calib-baseline-units", [](const std::string& d) { return OpenCv(d, Replace(kOpenCv, "-0.1, 0., 0.", "-120., 0., 0.")); }},
      {"calib-opencv-root-list", [](const std::string& d) { return OpenCv(d, "%YAML:1.0\n- 1\n- 2\n"); }},

      // PFM
      {"pfm-short-data",
       [](const std::string& d) { return EvalStereo(d, "Pf\n96 72\n-1\n" + std::string(100, '\0')); }},
      {"pfm-wrong-size",
       [](const std::string& d) { return EvalStereo(d, "Pf\n48 36\n-1\n" + std::string(48 * 36 * 4, '\0')); }},

      // Options file
      {"config-no-file", [](const std::string& d) { WriteDataset(d); return Run(d, "--config " + d + "/none.yaml"); }},
      {"config-syntax", [](const std::string& d) { return Config(d, "mapper:\n  tsdf:\n    voxel_size: [0.1\n"); }},
      {"config-nested", [](const std::string& d) { return Config(d, std::string(3000, '[') + std::string(3000, ']') + "\n"); }},
      {"config-size",
       [](const std::string& d) { return Config(d, "max_frames: [" + std::string((2 << 20) - 15, '0') + "]\n"); }},
      {"config-unknown-key", [](const std::string& d) { return Config(d, "mapper:\n  tsdf:\n    voxel_sise: 0.1\n"); }},
      {"config-not-an-integer", [](const std::string& d) { return Config(d, "max_frames: many\n"); }},
      {"config-duplicate-key", [](const std::string& d) { return Config(d, "max_frames: 2\nmax_frames: 3\n"); }},

      // Option ranges
      {"range-map-origin", [](const std::string& d) { WriteDataset(d); return Run(d, "--map-origin 1e6,0,0"); }},
      {"range-voxel-size", [](const std::string& d) { WriteDataset(d); return Run(d, "--voxel-size 0"); }},
      {"range-explore-budget", [](const std::string& d) { return "explore --budget-m inf --out " + d + "/out"; }},
      {"range-explore-seed",
       [](const std::string& d) { return "explore --seed 9223372036854775808 --out " + d + "/out"; }},
      {"range-voxel-size-absurd", [](const std::string& d) { WriteDataset(d); return Run(d, "--voxel-size 1e30"); }},
      {"range-truncation",
       [](const std::string& d) {
         WriteDataset(d);
         return Run(d, "--voxel-size 0.05 --truncation 0.01");
       }},
      {"range-num-disparities", [](const std::string& d) { WriteDataset(d); return Run(d, "--num-disparities 20"); }},
      {"range-block-size",
       [](const std::string& d) { return Config(d, "mapper:\n  stereo:\n    sgbm:\n      block_size: 4\n"); }},
      {"range-max-memory-mb", [](const std::string& d) { WriteDataset(d); return Run(d, "--max-memory-mb -3"); }},
      {"range-memory-cap", [](const std::string& d) { WriteDataset(d); return Run(d, "--max-memory-mb 0.5"); }},
      // Terabytes: more than any machine has, so the refusal does not depend on the one it runs on.
      {"range-memory-available", [](const std::string& d) { WriteDataset(d); return Run(d, "--voxel-size 0.0002"); }},
      {"range-checkpoint-needs-map",
       [](const std::string& d) {
         WriteDataset(d);
         return Run(d, "--checkpoint-every 2");
       }},
      {"range-render-width",
       [](const std::string& d) {
         Write(d + "/map.cmap", MapFile());
         return "mesh --map " + d + "/map.cmap --render-width 10 --out " + d + "/out";
       }},
      {"range-mesh-confidence-nan",
       [](const std::string& d) {
         Write(d + "/map.cmap", MapFile());
         return "mesh --map " + d + "/map.cmap --confidence-min nan --out " + d + "/out";
       }},
      {"range-tolerance", [](const std::string& d) { WriteDataset(d); return Run(d, "--tolerance 1e9"); }},
  };
  return cases;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  return lines;
}

TEST(ErrorsDoc, EveryRowHasACaseAndEveryCaseARow) {
  const auto doc = ReadErrorsDoc();
  EXPECT_GE(doc.size(), 40u);
  for (const auto& [id, row] : doc)
    EXPECT_EQ(Cases().count(id), 1u) << "docs/errors.md row `" << id << "` has no case here";
  for (const auto& [id, make] : Cases())
    EXPECT_EQ(doc.count(id), 1u) << "case " << id << " has no row in docs/errors.md";
}

TEST(ErrorsDoc, EveryRejectionPrintsItsRowAndLeavesNoMetrics) {
  const auto doc = ReadErrorsDoc();
  struct Job {
    std::string id, dir, args;
    testing::CommandResult result;
  };
  std::vector<Job> jobs;
  for (const auto& [id, make] : Cases()) {
    const std::string dir = testing::FreshTempDir("errors_doc_" + id);
    jobs.push_back({id, dir, make(dir), {}});
  }
  // Most of each run is the executable's start-up, not the check, so the runs go side by side.
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> workers;
  for (unsigned w = 0; w < std::clamp(std::thread::hardware_concurrency(), 2u, 8u); ++w)
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++)
        jobs[i].result = RunCommand(CONFMAP_CLI_PATH, jobs[i].args);
    });
  for (auto& w : workers) w.join();

  for (const Job& job : jobs) {
    SCOPED_TRACE(job.id + ": confmap " + job.args);
    const auto row = doc.find(job.id);
    if (row == doc.end()) continue;  // EveryRowHasACaseAndEveryCaseARow says so
    const std::string expected = kErrorPrefix + ReplaceAll(row->second.message, "{dir}", job.dir);
    const std::vector<std::string> lines = Lines(job.result.output);
    EXPECT_EQ(job.result.exit_code, 1) << job.result.output;
    if (lines.empty()) {
      ADD_FAILURE() << "no output";
      continue;
    }
    if (row->second.prefix)
      EXPECT_EQ(lines.back().substr(0, expected.size()), expected) << job.result.output;
    else
      EXPECT_EQ(lines.back(), expected) << job.result.output;
    const auto is_error = [](const std::string& l) { return l.rfind(kErrorPrefix, 0) == 0; };
    EXPECT_EQ(std::count_if(lines.begin(), lines.end(), is_error), 1) << job.result.output;
    EXPECT_FALSE(fs::exists(job.dir + "/out/metrics.json"));
  }
  if (!HasFailure())
    for (const Job& job : jobs) fs::remove_all(job.dir);  // kept when something failed, to look at
}

}  // namespace
}  // namespace confmap
