#include "confmap/core/atomic_file.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace confmap
