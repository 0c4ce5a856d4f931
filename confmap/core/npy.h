// NumPy .npy files of float32, for exchanging network inputs and outputs with Python. Owns: the
// format 1.0/2.0 header, little-endian float32 C-order data, shapes of any rank (0 = a scalar).
// Does not own: what the arrays mean (the callers: the RAFT-Stereo matcher, its tests).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace confmap {

struct NpyArray {
  std::vector<int64_t> shape;  // C order; empty = a scalar
  std::vector<float> data;     // product(shape) values

  int64_t Size() const;
  bool Empty() const { return data.empty(); }
};

// Throws confmap::Error naming the file if it is not a float32 little-endian C-order .npy file.
NpyArray ReadNpy(const std::string& path);
// Writes format 1.0 ('<f4', C order), replacing the file atomically.
void WriteNpy(const std::string& path, const NpyArray& array);

}  // namespace confmap
