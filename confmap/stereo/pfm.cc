#include "confmap/stereo/pfm.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {

void WritePfm(const std::string& path, const cv::Mat& image) {
  if (image.empty() || image.type() != CV_32F) Fail("{}: PFM needs a non-empty single-channel float image", path);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "Pf\n" << image.cols << " " << image.rows << "\n-1\n";  // negative scale = little-endian
    for (int y = image.rows - 1; y >= 0; --y)
      out.write(reinterpret_cast<const char*>(image.ptr<float>(y)), static_cast<std::streamsize>(image.cols * 4));
  });
}

namespace {

// One header line, '\n' excluded, without the whitespace around it ("\r", trailing spaces).
bool ReadHeaderLine(std::istream& in, std::string& line) {
  if (!std::getline(in, line)) return false;
  const auto first = line.find_first_not_of(" \t\r");
  const auto last = line.find_last_not_of(" \t\r");
  line = first == std::string::npos ? std::string() : line.substr(first, last - first + 1);
  return true;
}

}  // namespace

cv::Mat ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("{}: cannot open the PFM file", path);
  // The header is three text lines ("Pf", "<width> <height>", "<scale>") and the floats start right
  // after the third '\n'. Writers differ in the whitespace they leave inside those lines, so each
  // line is read whole rather than token by token.
  std::string magic, size_line, scale_line;
  if (!ReadHeaderLine(in, magic) || magic != "Pf") Fail("{}: not a grey PFM file (expected the 'Pf' header)", path);
  if (!ReadHeaderLine(in, size_line) || !ReadHeaderLine(in, scale_line))
    Fail("{}: the PFM header ends early (expected 'Pf', '<width> <height>' and '<scale>' lines)", path);
  int width = 0, height = 0;
  double scale = 0;
  std::istringstream size_in(size_line), scale_in(scale_line);
  std::string rest;
  if (!(size_in >> width >> height) || (size_in >> rest))
    Fail("{}: bad PFM size line '{}' (expected '<width> <height>')", path, size_line);
  if (!(scale_in >> scale) || (scale_in >> rest))
    Fail("{}: bad PFM scale line '{}' (expected one number)", path, scale_line);
  if (width <= 0 || height <= 0 || scale == 0) Fail("{}: bad PFM header (size {}x{}, scale {})", path, width, height, scale);
  // The header's size is checked against the bytes the file has before anything is allocated.
  const auto data_at = static_cast<std::uintmax_t>(in.tellg());
  const std::uintmax_t file_bytes = std::filesystem::file_size(path);
  const std::uintmax_t needed = static_cast<std::uintmax_t>(width) * static_cast<std::uintmax_t>(height) * 4;
  if (file_bytes < data_at || needed > file_bytes - data_at)
    Fail("{}: the header says {}x{} floats ({} bytes), the file has {} after its header", path, width, height, needed,
         file_bytes - std::min(file_bytes, data_at));
  cv::Mat image(height, width, CV_32F);
  const bool swap = scale > 0;  // positive scale = big-endian
  for (int y = height - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(image.ptr<float>(y)), static_cast<std::streamsize>(width * 4));
    if (!in) Fail("{}: the PFM file ends early (expected {}x{} floats)", path, width, height);
    if (swap) {
      auto* words = image.ptr<uint32_t>(y);
      for (int x = 0; x < width; ++x) words[x] = __builtin_bswap32(words[x]);
    }
  }
  return image;
}

}  // namespace confmap
