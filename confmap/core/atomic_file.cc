#include "confmap/core/atomic_file.h"

#include <fcntl.h>
#include <sys/file.h>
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

OutputFolder::OutputFolder(const std::string& path) {
  EnsureDirectory(path);
  const std::string lock = path + "/.confmap.lock";
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) Fail("{}: cannot write into the output folder: {}", path, std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    Fail("{}: another confmap job is writing into this output folder", path);
  }
  std::error_code ec;
  std::filesystem::remove(path + "/metrics.json", ec);
  if (ec) Fail("{}: cannot remove the previous run's metrics.json: {}", path, ec.message());
}

OutputFolder::~OutputFolder() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock; the empty lock file stays, harmless
}

}  // namespace confmap
