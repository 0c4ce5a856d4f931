#include "confmap/io/map_file.h"

#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>

#include "confmap/core/atomic_file.h"
#include "confmap/core/error.h"
#include "confmap/core/options.h"

namespace confmap {
namespace {

static_assert(sizeof(float) == 4, "the map format stores IEEE 754 binary32");

constexpr char kMagic[8] = {'C', 'O', 'N', 'F', 'M', 'A', 'P', '\x1a'};
constexpr char kEnd[8] = {'C', 'M', 'A', 'P', 'E', 'N', 'D', '\0'};
constexpr uint32_t kTsdfTag = 0x46445354;  // "TSDF" little-endian
constexpr uint32_t kEsdfTag = 0x46445345;  // "ESDF"
// distance, weight, confidence (f32), [format 2: distance variance (f32), observations (u16)],
// intensity, flags (u8)
constexpr uint32_t TsdfVoxelBytes(uint32_t version) { return version >= 2 ? 20 : 14; }
constexpr uint32_t kEsdfVoxelBytes = 8;    // distance (f32), site (3 × i8), flags (u8)
constexpr uint32_t kMaxMetaBytes = 1 << 20;

// Little-endian writer into a byte buffer.
class Writer {
 public:
  template <typename T>
  void Put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(&bytes_[at], &value, sizeof(T));
  }
  void PutBytes(const void* data, std::size_t size) { bytes_.append(static_cast<const char*>(data), size); }
  // CRC-32 of everything since `from`, appended.
  void PutCrc(std::size_t from) { Put<uint32_t>(Crc32(bytes_.data() + from, bytes_.size() - from)); }
  std::size_t size() const { return bytes_.size(); }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// Bounds-checked little-endian reader; every failure names the file and what it was reading.
class Reader {
 public:
  Reader(const std::string& path, std::string bytes) : path_(path), bytes_(std::move(bytes)) {}
  template <typename T>
  T Get(const std::string& what) {
    Need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  const char* Take(std::size_t size, const std::string& what) {
    Need(size, what);
    const char* p = bytes_.data() + at_;
    at_ += size;
    return p;
  }
  // Reads the CRC that follows the bytes since `from` and compares.
  void CheckCrc(std::size_t from, const std::string& what) {
    const uint32_t expected = Crc32(bytes_.data() + from, at_ - from);
    if (Get<uint32_t>(what + " checksum") != expected) Fail("{}: {} is corrupt (checksum mismatch)", path_, what);
  }
  std::size_t position() const { return at_; }
  std::size_t remaining() const { return bytes_.size() - at_; }
  std::size_t size() const { return bytes_.size(); }

 private:
  void Need(std::size_t size, const std::string& what) const {
    if (size > remaining()) Fail("{}: truncated in {} (file ends at byte {})", path_, what, bytes_.size());
  }
  std::string path_;
  std::string bytes_;
  std::size_t at_ = 0;
};

void PutTsdfVoxel(Writer& w, const TsdfVoxel& v) {
  w.Put<float>(v.distance);
  w.Put<float>(v.weight);
  w.Put<float>(v.confidence);
  w.Put<float>(v.distance_variance);
  w.Put<uint16_t>(v.observations);
  w.Put<uint8_t>(v.intensity);
  w.Put<uint8_t>(v.free_space ? 1 : 0);
}

void PutEsdfVoxel(Writer& w, const EsdfVoxel& v) {
  w.Put<float>(v.distance);
  for (int k = 0; k < 3; ++k) w.Put<int8_t>(v.site[k]);
  w.Put<uint8_t>(v.flags & static_cast<uint8_t>(~EsdfVoxel::kQueued));
}

template <typename VoxelT, typename SummaryT, typename PutVoxel>
void PutLayer(Writer& w, const Layer<VoxelT, SummaryT>& layer, uint32_t tag, uint32_t voxel_bytes, PutVoxel put) {
  const std::size_t header = w.size();
  w.Put<uint32_t>(tag);
  w.Put<uint32_t>(static_cast<uint32_t>(layer.geometry().voxels_per_block()));
  w.Put<uint32_t>(voxel_bytes);
  w.Put<uint64_t>(layer.size());
  w.PutCrc(header);
  for (const BlockIndex& index : layer.SortedIndices()) {
    const std::size_t start = w.size();
    w.Put<int32_t>(index.x);
    w.Put<int32_t>(index.y);
    w.Put<int32_t>(index.z);
    for (const VoxelT& v : *layer.Find(index)) put(w, v);
    w.PutCrc(start);
  }
}

// Reads one layer's blocks into `layer`; `read_voxel(bytes, voxel, linear)` decodes and validates one voxel.
template <typename VoxelT, typename SummaryT, typename ReadVoxel>
void GetLayer(Reader& r, const std::string& path, Layer<VoxelT, SummaryT>& layer, uint32_t tag, uint32_t voxel_bytes,
              const char* name, ReadVoxel read_voxel) {
  const std::size_t header = r.position();
  if (r.Get<uint32_t>(std::string(name) + " layer header") != tag) Fail("{}: expected the {} layer here", path, name);
  const uint32_t per_block = r.Get<uint32_t>(std::string(name) + " layer header");
  const uint32_t bytes = r.Get<uint32_t>(std::string(name) + " layer header");
  const uint64_t count = r.Get<uint64_t>(std::string(name) + " layer header");
  r.CheckCrc(header, std::string("the ") + name + " layer header");
  if (per_block != static_cast<uint32_t>(layer.geometry().voxels_per_block()) || bytes != voxel_bytes)
    Fail("{}: the {} layer has {} voxels of {} bytes per block; the header's geometry says {} of {}", path, name, per_block,
         bytes, layer.geometry().voxels_per_block(), voxel_bytes);
  const uint64_t block_bytes = 12 + uint64_t{per_block} * bytes + 4;
  if (count > r.remaining() / block_bytes)
    Fail("{}: the {} layer claims {} blocks, more than the {} bytes left can hold", path, name, count, r.remaining());
  for (uint64_t b = 0; b < count; ++b) {
    const std::size_t start = r.position();
    const std::string what = fmt::format("{} block {} of {}", name, b + 1, count);
    const BlockIndex index{r.Get<int32_t>(what), r.Get<int32_t>(what), r.Get<int32_t>(what)};
    const char* voxels = r.Take(std::size_t{per_block} * bytes, what);
    const std::string where = fmt::format("{} block ({}, {}, {})", name, index.x, index.y, index.z);
    r.CheckCrc(start, where);
    if (!layer.geometry().InRange(index))
      Fail("{}: {} lies outside the ±{} blocks a map can hold", path, where, layer.geometry().MaxBlockIndex());
    if (layer.Find(index)) Fail("{}: {} appears twice", path, where);
    auto& block = layer.Allocate(index);
    for (uint32_t i = 0; i < per_block; ++i) read_voxel(voxels + std::size_t{i} * bytes, block.voxel(i), where, i);
  }
}

template <typename T>
T Load(const char* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

}  // namespace

uint32_t Crc32(const void* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*>(data);
  while (size > 0) {
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = crc32(crc, p, chunk);
    p += chunk;
    size -= chunk;
  }
  return static_cast<uint32_t>(crc);
}

void SaveMap(const std::string& path, const TsdfLayer& tsdf, const EsdfLayer* esdf, MapFileInfo info) {
  info.esdf.enabled = esdf != nullptr;
  info.tsdf.voxel_size = tsdf.geometry().voxel_size();
  info.tsdf.voxels_per_side = tsdf.geometry().voxels_per_side();
  if (!info.origin.finite()) Fail("{}: the map origin ({}, {}, {}) is not finite", path, info.origin.x, info.origin.y, info.origin.z);
  // A writer never writes what its reader refuses.
  for (const BlockIndex& b : tsdf.SortedIndices())
    if (!tsdf.geometry().InRange(b))
      Fail("{}: TSDF block ({}, {}, {}) lies beyond the {:.0f} m from the map origin that a map can hold; move the "
           "origin (mapper.origin)", path, b.x, b.y, b.z, tsdf.geometry().Reach());
  const std::string meta = OptionsToYaml(info);
  Writer w;
  w.PutBytes(kMagic, sizeof(kMagic));
  w.Put<uint32_t>(kMapFormatVersion);
  w.Put<uint32_t>(static_cast<uint32_t>(meta.size()));
  w.PutBytes(meta.data(), meta.size());
  w.PutCrc(0);
  PutLayer(w, tsdf, kTsdfTag, TsdfVoxelBytes(kMapFormatVersion), PutTsdfVoxel);
  if (esdf) PutLayer(w, *esdf, kEsdfTag, kEsdfVoxelBytes, PutEsdfVoxel);
  const std::size_t end = w.size();
  w.PutBytes(kEnd, sizeof(kEnd));
  w.Put<uint64_t>(end + sizeof(kEnd) + 8 + 4);
  w.PutCrc(end);
  const std::string& bytes = w.bytes();
  WriteFileAtomically(path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

namespace {

// The header's options, after the signature and the format version.
MapFileInfo ReadHeader(Reader& r, const std::string& path, uint32_t& version_out) {
  if (std::memcmp(r.Take(sizeof(kMagic), "the header"), kMagic, sizeof(kMagic)) != 0)
    Fail("{}: not a confmap map file (no CONFMAP signature)", path);
  const uint32_t version = r.Get<uint32_t>("the header");
  const uint32_t meta_bytes = r.Get<uint32_t>("the header");
  if (meta_bytes > kMaxMetaBytes || meta_bytes > r.remaining())
    Fail("{}: the header claims {} bytes of options, the file has {} left", path, meta_bytes, r.remaining());
  const std::string meta(r.Take(meta_bytes, "the header options"), meta_bytes);
  r.CheckCrc(0, "the header");
  if (version == 0 || version > kMapFormatVersion)
    Fail("{}: map format version {}; this confmap reads versions 1 to {}", path, version, kMapFormatVersion);
  version_out = version;
  MapFileInfo info;
  try {
    OptionsReader reader(YAML::Load(meta), path + ": header");
    VisitFields(reader, info);
    reader.Finish();
  } catch (const YAML::Exception& e) {
    Fail("{}: the header options are not YAML ({})", path, e.what());
  }
  info.tsdf.Validate(path + ": header tsdf");
  if (info.frames < 0) Fail("{}: header frames: expected 0 or more, got {}", path, info.frames);
  if (!std::isfinite(info.last_time)) Fail("{}: header last_time: expected a finite stamp, got {}", path, info.last_time);
  if (!info.origin.finite())
    Fail("{}: header origin: expected finite coordinates, got ({}, {}, {})", path, info.origin.x, info.origin.y, info.origin.z);
  return info;
}

// Format 1 kept no distance statistics: its voxels load with them unknown (variance NaN,
// observations 0).
// `max_weight` bounds weight and confidence (the fusion clamps both there; confidence is at most 1
// under decoupled): a value of 1e30 is damage, not a measurement.
void GetTsdfVoxel(const char* p, TsdfVoxel& v, const std::string& path, const std::string& where, uint32_t i,
                  uint32_t version, float max_weight) {
  v.distance = Load<float>(p);
  v.weight = Load<float>(p + 4);
  v.confidence = Load<float>(p + 8);
  const char* rest = p + 12;
  v.distance_variance = std::numeric_limits<float>::quiet_NaN();
  v.observations = 0;
  if (version >= 2) {
    v.distance_variance = Load<float>(p + 12);
    v.observations = Load<uint16_t>(p + 16);
    rest = p + 18;
  }
  v.intensity = Load<uint8_t>(rest);
  const uint8_t flags = Load<uint8_t>(rest + 1);
  const bool variance_ok = std::isnan(v.distance_variance) || (v.distance_variance >= 0 && std::isfinite(v.distance_variance));
  const float bound = std::max(1.0f, max_weight) * (1.0f + 1e-5f);
  if (!std::isfinite(v.distance) || !(v.weight >= 0 && v.weight <= bound) || !(v.confidence >= 0 && v.confidence <= bound) ||
      !variance_ok || flags > 1)
    Fail("{}: {} voxel {} holds an impossible value (distance {}, weight {}, confidence {}, variance {}, flags {})", path,
         where, i, v.distance, v.weight, v.confidence, v.distance_variance, flags);
  v.free_space = flags == 1;
}

void GetEsdfVoxel(const char* p, EsdfVoxel& v, const std::string& path, const std::string& where, uint32_t i) {
  v.distance = Load<float>(p);
  for (int k = 0; k < 3; ++k) v.site[k] = Load<int8_t>(p + 4 + k);
  v.flags = Load<uint8_t>(p + 7);
  if (!std::isfinite(v.distance) || (v.flags & EsdfVoxel::kQueued) || v.flags > 15)
    Fail("{}: {} voxel {} holds an impossible value (distance {}, flags {})", path, where, i, v.distance, v.flags);
}

}  // namespace

LoadedMap LoadMap(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail("{}: no such map file", path);
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("{}: cannot open: {}", path, std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Reader r(path, std::move(bytes));
  uint32_t version = 0;
  const MapFileInfo info = ReadHeader(r, path, version);
  const GridGeometry geometry(info.tsdf.voxel_size, info.tsdf.voxels_per_side);
  LoadedMap map{info, TsdfLayer(geometry), std::nullopt, version};
  auto tsdf_voxel = [&](const char* p, TsdfVoxel& v, const std::string& where, uint32_t i) {
    GetTsdfVoxel(p, v, path, where, i, version, info.tsdf.max_weight);
  };
  GetLayer(r, path, map.tsdf, kTsdfTag, TsdfVoxelBytes(version), "TSDF", tsdf_voxel);
  for (const BlockIndex& index : map.tsdf.SortedIndices()) FinishBlockUpdate(*map.tsdf.Find(index));
  if (info.esdf.enabled) {
    map.esdf.emplace(geometry);
    auto esdf_voxel = [&](const char* p, EsdfVoxel& v, const std::string& where, uint32_t i) { GetEsdfVoxel(p, v, path, where, i); };
    GetLayer(r, path, *map.esdf, kEsdfTag, kEsdfVoxelBytes, "ESDF", esdf_voxel);
    map.tsdf.TakeChanged(ChangeConsumer::kEsdf);  // the ESDF came with the map: it is up to date
  }
  const std::size_t end = r.position();
  if (std::memcmp(r.Take(sizeof(kEnd), "the end marker"), kEnd, sizeof(kEnd)) != 0)
    Fail("{}: no end marker after the last layer (byte {})", path, end);
  const uint64_t length = r.Get<uint64_t>("the end marker");
  r.CheckCrc(end, "the end marker");
  if (length != r.size() || r.remaining() != 0) Fail("{}: {} bytes, the end marker says {}", path, r.size(), length);
  return map;
}

}  // namespace confmap
