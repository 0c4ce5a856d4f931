// A parallel-for over [0, n) on a fixed number of threads. Work items are handed out in order from
// an atomic counter; callers write results into per-item slots, so outputs never depend on the
// thread count or on scheduling.
#pragma once

#include <cstddef>
#include <functional>

namespace confmap {

// Number of threads to use for `requested`: 0 (or less) = all hardware threads; more than
// kMaxThreadsPerCore per hardware thread are capped there.
inline constexpr int kMaxThreadsPerCore = 4;
int ResolveThreadCount(int requested);

// Calls fn(i) for every i in [0, n) on `threads` threads (0 = all cores). Exceptions thrown by fn
// are rethrown on the calling thread (the first one wins).
void ParallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace confmap
