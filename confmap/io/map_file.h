// The map file (.cmap, docs/map_format.md): a TSDF layer with its confidence, the ESDF layer when
// there is one, and the options that shaped them. Owns: the byte layout, its checksums (CRC-32 over
// the header and over every block, so every byte is covered) and the checks a reader makes before
// it trusts a count. Does not own: what the layers mean (tsdf/, esdf/) or when maps are saved
// (pipeline/).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "confmap/esdf/esdf_integrator.h"
#include "confmap/map/origin.h"
#include "confmap/tsdf/tsdf_integrator.h"

namespace confmap {

// 2 added each voxel's distance variance and observation count, and the map origin; files of
// format 1 still load (at origin zero).
inline constexpr uint32_t kMapFormatVersion = 2;

// What a map file says about its map besides the voxels.
struct MapFileInfo {
  TsdfOptions tsdf;     // the options that shaped the TSDF (voxel size, truncation, weighting, update rule, …)
  EsdfOptions esdf;     // esdf.enabled: the file holds an ESDF layer built with these options
  int64_t frames = 0;   // frames fused into the map
  double last_time = 0; // stamp of the last frame fused, seconds: a resumed run continues after it
  MapOrigin origin;     // world position of the map's (0, 0, 0); absent (zero) in files before it
};

template <class V>
void VisitFields(V& v, MapFileInfo& o) {
  v("tsdf", o.tsdf);
  v("esdf", o.esdf);
  v("frames", o.frames);
  v("last_time", o.last_time);
  v("origin", o.origin);
}

struct LoadedMap {
  MapFileInfo info;
  TsdfLayer tsdf;
  std::optional<EsdfLayer> esdf;
  uint32_t format_version = kMapFormatVersion;  // of the file it came from
};

// Writes the map under a temporary name, fsyncs it and renames it into place. `esdf` may be null;
// info.esdf.enabled is set from it. Throws confmap::Error naming `path`.
void SaveMap(const std::string& path, const TsdfLayer& tsdf, const EsdfLayer* esdf, MapFileInfo info);

// Reads a map file. Any corruption, truncation or version it cannot read gives one confmap::Error
// naming the file and, where it lies in one, the block; counts are checked against the file size
// before anything is allocated.
LoadedMap LoadMap(const std::string& path);

// CRC-32 (IEEE 802.3, zlib's) of `size` bytes.
uint32_t Crc32(const void* data, std::size_t size);

}  // namespace confmap
