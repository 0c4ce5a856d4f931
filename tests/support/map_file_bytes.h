// A map file written byte by byte as docs/map_format.md lays out format 1 (14-byte voxels), for
// tests that need a file the writer would not make: an older format, a later version number, an
// impossible header.
#pragma once

#include <cstdint>
#include <string>

namespace confmap::testing {

// The header YAML of a 2-voxel-per-side grid at 5 cm.
inline const std::string kHandWrittenMapMeta = "tsdf:\n  voxel_size: 0.05\n  voxels_per_side: 2\n";

// One block at the origin whose 8 voxels were seen once, 1 cm in front of a surface (weight 1,
// `confidence`), under the header `meta` and the format number `version`, checksums intact.
std::string HandWrittenMapFile(const std::string& meta = kHandWrittenMapMeta, uint32_t version = 1,
                               float confidence = 0.5f);

}  // namespace confmap::testing
