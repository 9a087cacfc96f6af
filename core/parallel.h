// One outer parallel loop (docs/performance.md): static, deterministic chunking over [begin, end).
// Chunk boundaries depend only on the range and the grain, never on scheduling, so code that
// writes per-chunk outputs and reduces them in chunk order is deterministic for any thread count.
#pragma once

#include <cstdint>
#include <functional>

namespace unislam {

// Sets the worker count for parallel_for (0 = all hardware threads). Process-wide: the
// application sets it once (apps/unislam/main.cpp, the global --threads); library code that must
// run with another count (a SLAM run's system.threads) uses ScopedThreadCount instead.
void set_num_threads(int n);
int num_threads();

// Sets the worker count for the guard's lifetime (n <= 0: leaves it as it is) and restores the
// previous count on destruction.
class ScopedThreadCount {
 public:
  explicit ScopedThreadCount(int n);
  ~ScopedThreadCount();
  ScopedThreadCount(const ScopedThreadCount&) = delete;
  ScopedThreadCount& operator=(const ScopedThreadCount&) = delete;

 private:
  int saved_ = 0;  // the explicit count before (0 = the default)
  bool active_ = false;
};

// Calls fn(chunk_begin, chunk_end, chunk_index) for consecutive chunks of `grain` items.
void parallel_for(int64_t begin, int64_t end, int64_t grain,
                  const std::function<void(int64_t, int64_t, int64_t)>& fn);

// Flush-to-zero and denormals-are-zero on the calling thread for the guard's lifetime; the
// previous mode is restored on destruction. parallel_for holds one around its chunks and the SLAM
// run loop one per thread, so results do not depend on what a thread ran before, and worker
// threads shared with other code are left as they were found.
class ScopedDeterministicFpMode {
 public:
  ScopedDeterministicFpMode();
  ~ScopedDeterministicFpMode();
  ScopedDeterministicFpMode(const ScopedDeterministicFpMode&) = delete;
  ScopedDeterministicFpMode& operator=(const ScopedDeterministicFpMode&) = delete;

 private:
  unsigned saved_csr_;
};

// Number of chunks parallel_for will use for the range, for sizing per-chunk outputs.
inline int64_t parallel_chunk_count(int64_t begin, int64_t end, int64_t grain) {
  if (end <= begin) return 0;
  if (grain < 1) grain = 1;
  return (end - begin + grain - 1) / grain;
}

}  // namespace unislam
