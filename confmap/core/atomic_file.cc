#include "confmap/core/atomic_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "confmap/core/error.h"

namespace confmap {
namespace {

// The temporaries being written, readable from a signal handler: fixed slots, claimed with an
// atomic flag, holding a NUL-terminated path (async-signal-safe code may only call unlink).
constexpr int kSlots = 32;
constexpr std::size_t kPathMax = 4096;
struct TempSlot {
  std::atomic<bool> claimed{false};
  std::atomic<bool> ready{false};
  char path[kPathMax];
};
TempSlot g_slots[kSlots];

extern "C" void RemoveTemporariesAndDie(int signal_number) {
  for (TempSlot& slot : g_slots)
    if (slot.ready.load()) ::unlink(slot.path);
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

TemporaryRegistration::TemporaryRegistration(const std::string& path) {
  // A path too long or a full table only loses the cleanup on a signal, never the write.
  if (path.size() >= kPathMax) return;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (g_slots[i].claimed.compare_exchange_strong(expected, true)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].ready.store(true);
      slot_ = i;
      return;
    }
  }
}

TemporaryRegistration::~TemporaryRegistration() {
  if (slot_ < 0) return;
  g_slots[slot_].ready.store(false);
  g_slots[slot_].claimed.store(false);
}

void RemoveTemporariesOnSignal() {
  for (int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action {};
    action.sa_handler = RemoveTemporariesAndDie;
    sigemptyset(&action.sa_mask);
    ::sigaction(signal_number, &action, nullptr);
  }
}

namespace {

// fsync on a descriptor of its own: the stream's buffers are already closed, and fsync flushes the
// file (or the folder's entry) whichever descriptor names it.
bool Sync(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  return ::close(fd) == 0 && ok;
}

}  // namespace

void WriteFileAtomically(const std::string& given, const std::function<void(std::ostream&)>& write) {
  // A symbolic link is followed: the rename replaces the file it names, not the link (which
  // would leave the target stale and the link turned into a copy).
  std::error_code ec;
  std::string path = given;
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(given, ec))) {
    path = std::filesystem::weakly_canonical(given, ec).string();
    if (ec) Fail("{}: cannot follow the link: {}", given, ec.message());
  }
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  const TemporaryRegistration registration(temp);
  try {
    {
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      if (!out) Fail("{}: cannot open for writing: {}", path, std::strerror(errno));
      write(out);
      out.close();
      if (!out) Fail("{}: write failed: {}", path, std::strerror(errno != 0 ? errno : EIO));
    }
    if (!Sync(temp, O_RDONLY)) Fail("{}: cannot flush to disk: {}", path, std::strerror(errno));
    if (std::rename(temp.c_str(), path.c_str()) != 0) Fail("{}: cannot rename into place: {}", path, std::strerror(errno));
  } catch (...) {
    std::remove(temp.c_str());
    throw;
  }
  // The rename must reach the disk too; a folder that cannot be synced loses only that guarantee.
  Sync(std::filesystem::absolute(path).parent_path().string(), O_RDONLY | O_DIRECTORY);
}

std::string JsonFileText(const nlohmann::json& json, int indent) {
  return json.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

void RemoveStaleOutputs(const std::string& dir, const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    std::error_code ec;
    std::filesystem::remove(dir + "/" + name, ec);
    if (ec) Fail("{}/{}: cannot remove the previous job's file: {}", dir, name, ec.message());
  }
}

void EnsureDirectory(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec || !std::filesystem::is_directory(path)) Fail("{}: cannot create output folder: {}", path, ec.message());
}

FileLock::FileLock(const std::string& lock_path, const std::string& held) {
  fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("{}: cannot create the lock file: {}", lock_path, std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    Fail("{}", held);
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock; the empty lock file stays, harmless
}

MapFileLock::MapFileLock(const std::string& map_path) {
  const std::filesystem::path p = std::filesystem::absolute(map_path);
  lock_ = std::make_unique<FileLock>((p.parent_path() / ("." + p.filename().string() + ".lock")).string(),
                                     fmt::format("{}: another confmap job is saving this map; give each job its own "
                                                 "map file", map_path));
}

OutputFolder::OutputFolder(const std::string& path) {
  EnsureDirectory(path);
  const std::string lock = path + "/.confmap.lock";
  if (::access(path.c_str(), W_OK) != 0) Fail("{}: cannot write into the output folder: {}", path, std::strerror(errno));
  lock_ = std::make_unique<FileLock>(lock, path + ": another confmap job is writing into this output folder");
  std::error_code ec;
  std::filesystem::remove(path + "/metrics.json", ec);
  if (ec) Fail("{}: cannot remove the previous run's metrics.json: {}", path, ec.message());
}

OutputFolder::~OutputFolder() = default;

}  // namespace confmap
