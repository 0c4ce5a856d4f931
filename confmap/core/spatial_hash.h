// The spatial hash of integer 3-D cells that every hash map of blocks, voxels or cells uses:
// Teschner et al.'s large primes, in unsigned arithmetic so that negative coordinates wrap
// instead of overflowing.
#pragma once

#include <cstddef>
#include <cstdint>

namespace confmap {

inline std::size_t SpatialHash(int64_t x, int64_t y, int64_t z) {
  return static_cast<std::size_t>(x) * 73856093u ^ static_cast<std::size_t>(y) * 19349669u ^
         static_cast<std::size_t>(z) * 83492791u;
}

}  // namespace confmap
