#include "confmap/core/npy.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "confmap/core/error.h"
#include "confmap/core/atomic_file.h"

namespace confmap {
namespace {

static_assert(sizeof(float) == 4, "float32 expected");

bool LittleEndian() {
  const uint16_t one = 1;
  uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// The value text of `'key': value` in the header dict, up to the next top-level comma or brace.
std::string HeaderValue(const std::string& header, const std::string& key, const std::string& path) {
  const std::string quoted = "'" + key + "'";
  const std::size_t at = header.find(quoted);
  if (at == std::string::npos) Fail("{}: the .npy header has no '{}' ({})", path, key, header);
  std::size_t i = header.find(':', at + quoted.size());
  if (i == std::string::npos) Fail("{}: malformed .npy header ({})", path, header);
  ++i;
  while (i < header.size() && header[i] == ' ') ++i;
  int depth = 0;
  std::size_t end = i;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
    if (depth < 0) Fail("{}: malformed .npy header ({})", path, header);
  }
  return header.substr(i, end - i);
}

}  // namespace

int64_t NpyArray::Size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

namespace {

// The header text after the magic, its length read by format version and checked against the file.
std::string ReadNpyHeader(std::ifstream& in, const std::string& path) {
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0) Fail("{}: not a .npy file (bad magic)", path);
  const int major = static_cast<uint8_t>(magic[6]);
  uint32_t header_len = 0;
  if (major == 1) {
    uint8_t b[2];
    if (!in.read(reinterpret_cast<char*>(b), 2)) Fail("{}: truncated .npy header", path);
    header_len = b[0] | (b[1] << 8);
  } else if (major == 2 || major == 3) {
    uint8_t b[4];
    if (!in.read(reinterpret_cast<char*>(b), 4)) Fail("{}: truncated .npy header", path);
    header_len = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<uint32_t>(b[3]) << 24);
  } else {
    Fail("{}: unsupported .npy format version {}", path, major);
  }
  // The length comes from the file: check it against what the file holds before allocating.
  const std::streampos header_start = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff left = in.tellg() - header_start;
  in.seekg(header_start);
  if (header_len > left) Fail("{}: the .npy header claims {} bytes, the file holds {} after it", path, header_len, left);
  std::string header(header_len, '\0');
  if (!in.read(header.data(), header_len)) Fail("{}: truncated .npy header", path);
  return header;
}

// The header's shape tuple, "(2, 3)" or "(5,)".
std::vector<int64_t> ParseShape(const std::string& shape_text, const std::string& path) {
  if (shape_text.size() < 2 || shape_text.front() != '(' || shape_text.back() != ')')
    Fail("{}: malformed shape {} in the .npy header", path, shape_text);
  std::vector<int64_t> shape;
  std::stringstream dims(shape_text.substr(1, shape_text.size() - 2));
  std::string item;
  while (std::getline(dims, item, ',')) {
    if (item.find_first_not_of(' ') == std::string::npos) continue;
    try {
      std::size_t used = 0;
      const long long d = std::stoll(item, &used);
      if (d < 0) throw std::invalid_argument("negative");
      shape.push_back(d);
    } catch (const std::exception&) {
      Fail("{}: malformed shape {} in the .npy header", path, shape_text);
    }
  }
  return shape;
}

// Whether the shape's values fit in `available` floats, without overflowing on the way.
bool Fits(const std::vector<int64_t>& shape, std::uintmax_t available) {
  std::uintmax_t count = 1;
  for (int64_t d : shape) {
    if (d != 0 && count > available / static_cast<std::uintmax_t>(d)) return false;
    count *= static_cast<std::uintmax_t>(d);
  }
  return count <= available;
}

}  // namespace

NpyArray ReadNpy(const std::string& path) {
  if (!LittleEndian()) Fail("{}: reading .npy files needs a little-endian machine", path);
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("{}: cannot open the .npy file", path);
  const std::string header = ReadNpyHeader(in, path);
  const std::string descr = HeaderValue(header, "descr", path);
  if (descr != "'<f4'") Fail("{}: expected float32 little-endian data ('<f4'), got {}", path, descr);
  const std::string fortran = HeaderValue(header, "fortran_order", path);
  if (fortran != "False") Fail("{}: expected C order (fortran_order False), got {}", path, fortran);
  const std::string shape_text = HeaderValue(header, "shape", path);
  NpyArray out;
  out.shape = ParseShape(shape_text, path);
  // The shape is checked against the bytes the file has before anything is allocated.
  const auto data_at = static_cast<std::uintmax_t>(in.tellg());
  const std::uintmax_t file_bytes = std::filesystem::file_size(path);
  const std::uintmax_t available = file_bytes >= data_at ? (file_bytes - data_at) / 4 : 0;
  if (!Fits(out.shape, available))
    Fail("{}: the shape {} asks for more float32 values than the {} the file holds", path, shape_text, available);
  out.data.resize(static_cast<std::size_t>(out.Size()));
  if (!in.read(reinterpret_cast<char*>(out.data.data()), static_cast<std::streamsize>(out.data.size() * 4)))
    Fail("{}: truncated .npy data (expected {} float32 values)", path, out.data.size());
  return out;
}

void WriteNpy(const std::string& path, const NpyArray& array) {
  if (!LittleEndian()) Fail("{}: writing .npy files needs a little-endian machine", path);
  if (static_cast<int64_t>(array.data.size()) != array.Size())
    Fail("{}: internal: {} values for a shape of {} elements", path, array.data.size(), array.Size());
  // As Python prints the tuple, so the file matches numpy.save byte for byte: (5,), (1, 2, 3).
  std::string shape = "(";
  for (std::size_t i = 0; i < array.shape.size(); ++i) shape += (i ? ", " : "") + std::to_string(array.shape[i]);
  if (array.shape.size() == 1) shape += ",";
  shape += ")";
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
  // Magic (6) + version (2) + length (2) + header + '\n' is padded with spaces to a multiple of 64.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = static_cast<uint16_t>(header.size());
    const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
    out.write(len_bytes, 2);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(array.data.data()), static_cast<std::streamsize>(array.data.size() * 4));
  });
}

}  // namespace confmap
