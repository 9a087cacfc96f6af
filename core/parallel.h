// One outer parallel loop (performance.md): static, deterministic chunking over [begin, end).
// Chunk boundaries depend only on the range and the grain, never on scheduling, so code that
// writes per-chunk outputs and reduces them in chunk order is deterministic for any thread count.
#pragma once

#include <cstdint>
#include <functional>

namespace unislam {

// Sets the worker count for parallel_for (0 = all hardware threads). Process-wide.
void set_num_threads(int n);
int num_threads();

// Calls fn(chunk_begin, chunk_end, chunk_index) for consecutive chunks of `grain` items.
void parallel_for(int64_t begin, int64_t end, int64_t grain,
                  const std::function<void(int64_t, int64_t, int64_t)>& fn);

// Sets flush-to-zero / denormals-are-zero on the calling thread; parallel_for does this on every
// chunk, so floating-point results do not depend on the thread's history.
void set_deterministic_fp_mode();

// Number of chunks parallel_for will use for the range, for sizing per-chunk outputs.
inline int64_t parallel_chunk_count(int64_t begin, int64_t end, int64_t grain) {
  if (end <= begin) return 0;
  if (grain < 1) grain = 1;
  return (end - begin + grain - 1) / grain;
}

}  // namespace unislam
