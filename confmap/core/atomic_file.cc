#include "confmap/core/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "confmap/core/error.h"

namespace confmap {

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  try {
    {
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      if (!out) Fail("{}: cannot open for writing: {}", path, std::strerror(errno));
      write(out);
      out.flush();
      if (!out) Fail("{}: write failed", path);
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) Fail("{}: cannot rename into place: {}", path, std::strerror(errno));
  } catch (...) {
    std::remove(temp.c_str());
    throw;
  }
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

void EnsureDirectory(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec || !std::filesystem::is_directory(path)) Fail("{}: cannot create output folder: {}", path, ec.message());
}

}  // namespace confmap
