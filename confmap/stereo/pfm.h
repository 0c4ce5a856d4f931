// Portable float maps (PFM), the format Middlebury and most stereo tools use for disparity and
// depth. Owns: reading and writing single-channel little-endian PFM (NaN kept as NaN).
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace confmap {

// Writes a CV_32F single-channel image atomically (rows bottom-to-top, as the format says).
void WritePfm(const std::string& path, const cv::Mat& image);

// Reads a grey PFM ("Pf", either byte order, any whitespace around the header's numbers) into
// CV_32F; the scale's magnitude is ignored. Throws naming the file.
cv::Mat ReadPfm(const std::string& path);

}  // namespace confmap
