#include "confmap/core/atomic_file.h"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "confmap/core/error.h"
#include "tests/support/cli.h"

namespace confmap {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::string& path) {
  try {
    OutputFolder folder(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "(claimed)";
}

TEST(OutputFolder, OneJobAtATimeAndNoStaleMetrics) {
  const std::string dir = testing::FreshTempDir("output_folder") + "/out";
  {
    const OutputFolder first(dir);
    EXPECT_TRUE(fs::is_directory(dir));
    // A second job (flock locks per open file, so a second claim in one process stands for it).
    EXPECT_EQ(ErrorOf(dir), dir + ": another confmap job is writing into this output folder");
    WriteTextFileAtomically(dir + "/metrics.json", "{}\n");
  }
  // Released: the next job claims it, and the finished run's metrics.json goes until it writes its own.
  EXPECT_EQ(ErrorOf(dir), "(claimed)");
  EXPECT_FALSE(fs::exists(dir + "/metrics.json"));
  // Control: without the claim the file stays.
  WriteTextFileAtomically(dir + "/metrics.json", "{}\n");
  EXPECT_TRUE(fs::exists(dir + "/metrics.json"));

  // A folder that cannot be made is named.
  const std::string file = testing::FreshTempDir("output_file") + "/plain";
  std::ofstream(file) << "x";
  EXPECT_EQ(ErrorOf(file + "/out").rfind(file + "/out: cannot create output folder", 0), 0u) << ErrorOf(file + "/out");
}

TEST(MapFileLock, TwoJobsSavingOneMapRefuseInsteadOfRacing) {
  const std::string dir = testing::FreshTempDir("map_lock");
  {
    const MapFileLock first(dir + "/dive.cmap");
    try {
      const MapFileLock second(dir + "/dive.cmap");  // flock locks per open file: a second job
      ADD_FAILURE() << "two jobs hold one map";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), dir + "/dive.cmap: another confmap job is saving this map; give each job its own map file");
    }
    const MapFileLock other(dir + "/other.cmap");  // control: another map is free
  }
  const MapFileLock again(dir + "/dive.cmap");  // released with its job
}

TEST(WriteFileAtomically, ALinkIsFollowedAndAFailedWriteSaysWhy) {
  const std::string dir = testing::FreshTempDir("atomic_link");
  fs::create_directories(dir + "/maps");
  WriteTextFileAtomically(dir + "/maps/site.cmap", "old\n");
  fs::create_symlink("maps/site.cmap", dir + "/latest.cmap");
  WriteTextFileAtomically(dir + "/latest.cmap", "new\n");
  EXPECT_TRUE(fs::is_symlink(dir + "/latest.cmap")) << "the link stays a link";
  std::ifstream in(dir + "/maps/site.cmap");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "new") << "and the file it names is the one written";

  // A full disk, as a file-size limit: the error gives the system's reason, not only that it failed.
  ::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ::getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 4096;
  ::setrlimit(RLIMIT_FSIZE, &small);
  std::string message;
  try {
    WriteTextFileAtomically(dir + "/big.cmap", std::string(1 << 20, 'x'));
  } catch (const Error& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, SIG_DFL);
  EXPECT_EQ(message, dir + "/big.cmap: write failed: " + std::strerror(EFBIG));
  EXPECT_FALSE(fs::exists(dir + "/big.cmap"));
  EXPECT_FALSE(fs::exists(dir + "/big.cmap.tmp-" + std::to_string(::getpid())));
}

// A child process is stopped by SIGTERM in the middle of an atomic write (its writer has written
// a first part and waits): with RemoveTemporariesOnSignal its temporary goes, and it still dies of
// the signal. Control: without the handlers the half-written temporary stays behind.
bool TemporaryLeftBySignalledWriter(const std::string& dir, bool handlers) {
  int ready[2];
  if (::pipe(ready) != 0) return false;
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(ready[0]);
    if (handlers) RemoveTemporariesOnSignal();
    WriteFileAtomically(dir + "/map.cmap", [&](std::ostream& out) {
      out << std::string(1 << 16, 'x') << std::flush;
      const char byte = 1;
      (void)!::write(ready[1], &byte, 1);
      ::pause();  // the signal arrives here
    });
    ::_exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  EXPECT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ::kill(child, SIGTERM);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "the child must die of the signal";
  EXPECT_FALSE(fs::exists(dir + "/map.cmap"));
  return fs::exists(dir + "/map.cmap.tmp-" + std::to_string(child));
}

TEST(WriteFileAtomically, ASignalMidWriteLeavesNoTemporary) {
  const std::string dir = testing::FreshTempDir("atomic_signal");
  EXPECT_FALSE(TemporaryLeftBySignalledWriter(dir, /*handlers=*/true));
  EXPECT_TRUE(TemporaryLeftBySignalledWriter(dir, /*handlers=*/false));
}

}  // namespace
}  // namespace confmap
