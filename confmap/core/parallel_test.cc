#include "confmap/core/parallel.h"

#include <gtest/gtest.h>

#include <numeric>
#include <vector>

#include "confmap/core/error.h"

namespace confmap {
namespace {

TEST(ParallelFor, VisitsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 5}) {
    std::vector<int> hits(1000, 0);
    ParallelFor(hits.size(), threads, [&](std::size_t i) { hits[i] += 1; });
    EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 1000);
    for (int h : hits) EXPECT_EQ(h, 1);
  }
}

TEST(ParallelFor, ThreadCountsAreCappedAtAFewPerCore) {
  const int cores = ResolveThreadCount(0);
  EXPECT_GE(cores, 1);
  EXPECT_EQ(ResolveThreadCount(1), 1);
  EXPECT_EQ(ResolveThreadCount(-3), cores);
  EXPECT_EQ(ResolveThreadCount(10000), kMaxThreadsPerCore * cores);
  EXPECT_EQ(ResolveThreadCount(cores + 1), cores + 1);  // a few more than the cores stay as asked
}

TEST(ParallelFor, RethrowsWorkerErrors) {
  EXPECT_THROW(ParallelFor(100, 2, [](std::size_t i) { if (i == 57) Fail("item {}", i); }), Error);
}

}  // namespace
}  // namespace confmap
