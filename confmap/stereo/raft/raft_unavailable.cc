// The RAFT-Stereo factories of a build without libtorch: they say so, and how to get it.
#include "confmap/core/error.h"
#include "confmap/stereo/raft/raft_matcher.h"

namespace confmap {

namespace {
constexpr const char* kHint =
    "the RAFT-Stereo matcher needs it (install libtorch-dev, e.g. scripts/install-deps.sh, and configure with "
    "-DCONFMAP_WITH_TORCH=ON)";
}

bool RaftAvailable() { return false; }

std::unique_ptr<RaftMatcher> MakeRaftMatcher(const RaftOptions&, bool, int) {
  Fail("confmap was built without libtorch: {}", kHint);
}

std::unique_ptr<RaftMatcher> MakeRandomRaftMatcher(const RaftModelConfig&, uint64_t, int) {
  Fail("confmap was built without libtorch: {}", kHint);
}

}  // namespace confmap
