#include "confmap/stereo/pfm.h"

#include <cstdint>
#include <cstring>
#include <fstream>

#include "confmap/core/error.h"
#include "confmap/io/atomic_file.h"

namespace confmap {

void WritePfm(const std::string& path, const cv::Mat& image) {
  if (image.empty() || image.type() != CV_32F) Fail("{}: PFM needs a non-empty single-channel float image", path);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "Pf\n" << image.cols << " " << image.rows << "\n-1\n";  // negative scale = little-endian
    for (int y = image.rows - 1; y >= 0; --y)
      out.write(reinterpret_cast<const char*>(image.ptr<float>(y)), static_cast<std::streamsize>(image.cols * 4));
  });
}

cv::Mat ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("{}: cannot open the PFM file", path);
  std::string magic;
  int width = 0, height = 0;
  double scale = 0;
  in >> magic >> width >> height >> scale;
  if (!in || magic != "Pf") Fail("{}: not a grey PFM file (expected the 'Pf' header)", path);
  if (width <= 0 || height <= 0 || scale == 0) Fail("{}: bad PFM header (size {}x{}, scale {})", path, width, height, scale);
  in.get();  // the single whitespace byte after the scale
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
