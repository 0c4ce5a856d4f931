// Writing output files so that no half-written file is ever left under the final name: data go to
// `<path>.tmp-<pid>`, registered for removal on a signal, reach the disk (fsync), and are renamed
// into place only then; the folder is synced after the rename. Every writer of an output uses it.
#pragma once

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace confmap {

// Calls write(stream) on a temporary file next to `path`, syncs it and renames it to `path` (to the
// file a symbolic link at `path` names). On any error (thrown by write, a failed stream or sync)
// the temporary is removed and confmap::Error names `path` and the system's reason.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

void WriteTextFileAtomically(const std::string& path, const std::string& text);

// JSON as the text of an output file (indented, a newline at the end). Strings that are not valid
// UTF-8, such as a folder's name in another encoding, are written with U+FFFD in place of their
// bad bytes rather than failing the write at the end of a run.
std::string JsonFileText(const nlohmann::json& json, int indent = 2);

// Makes SIGINT, SIGTERM and SIGHUP remove the temporaries of the writes in progress before the
// process ends with that signal, so an interrupted job leaves no `*.tmp-<pid>` beside its
// outputs (the final names hold the previous complete file or nothing). Call once, early in main.
void RemoveTemporariesOnSignal();

// Registers a temporary file for RemoveTemporariesOnSignal while the object lives; writers of
// scratch files (a map's spilled blocks) use it so that a signal removes those too.
class TemporaryRegistration {
 public:
  explicit TemporaryRegistration(const std::string& path);
  ~TemporaryRegistration();
  TemporaryRegistration(const TemporaryRegistration&) = delete;
  TemporaryRegistration& operator=(const TemporaryRegistration&) = delete;

 private:
  int slot_ = -1;
};

// Removes the files `names` from `dir` where they exist: outputs an earlier job wrote into a folder
// that this job does not write (the ESDF's, when it is off), so the folder describes one job.
// Throws naming a file that cannot be removed.
void RemoveStaleOutputs(const std::string& dir, const std::vector<std::string>& names);

// Creates the folder (and parents) or throws naming it.
void EnsureDirectory(const std::string& path);

// An exclusive advisory lock (flock) on `lock_path`, created if absent, for the object's lifetime;
// throws confmap::Error(`held`) when another process holds it.
class FileLock {
 public:
  FileLock(const std::string& lock_path, const std::string& held);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

// A map file claimed by one job while it checkpoints and saves it (`.<name>.lock` beside it), so
// that two runs given one --save-map refuse instead of racing. Throws naming the map.
class MapFileLock {
 public:
  explicit MapFileLock(const std::string& map_path);

 private:
  std::unique_ptr<FileLock> lock_;
};

// An output folder claimed by one job for its lifetime, before its first frame: created, checked
// writable, locked against a second confmap writing into it at the same time (flock on
// OUT/.confmap.lock), and cleared of a stale metrics.json, so that a folder holding metrics.json
// is always a finished run's. Throws naming the folder.
class OutputFolder {
 public:
  explicit OutputFolder(const std::string& path);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

 private:
  std::unique_ptr<FileLock> lock_;
};

}  // namespace confmap
