#include "tests/support/map_file_bytes.h"

#include <cstring>

#include "confmap/io/map_file.h"

namespace confmap::testing {
namespace {

template <typename T>
void Put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // x86/ARM little-endian hosts, as the format
  out.append(bytes, sizeof(T));
}

void PutCrc(std::string& out, std::size_t from) { Put<uint32_t>(out, Crc32(out.data() + from, out.size() - from)); }

}  // namespace

std::string HandWrittenMapFile(const std::string& meta, uint32_t version, float confidence) {
  std::string m = std::string("CONFMAP\x1a", 8);
  Put<uint32_t>(m, version);
  Put<uint32_t>(m, static_cast<uint32_t>(meta.size()));
  m += meta;
  PutCrc(m, 0);
  const std::size_t layer = m.size();
  m += "TSDF";
  Put<uint32_t>(m, 8);   // voxels per block
  Put<uint32_t>(m, 14);  // bytes per voxel (format 1)
  Put<uint64_t>(m, 1);   // blocks
  PutCrc(m, layer);
  const std::size_t block = m.size();
  for (int k = 0; k < 3; ++k) Put<int32_t>(m, 0);
  for (int i = 0; i < 8; ++i) {
    Put<float>(m, 0.01f);  // distance
    Put<float>(m, 1.0f);   // weight
    Put<float>(m, confidence);
    Put<uint8_t>(m, 0);    // intensity
    Put<uint8_t>(m, 0);    // flags
  }
  PutCrc(m, block);
  const std::size_t end = m.size();
  m += std::string("CMAPEND\0", 8);
  Put<uint64_t>(m, end + 20);  // the file's length
  PutCrc(m, end);
  return m;
}

}  // namespace confmap::testing
