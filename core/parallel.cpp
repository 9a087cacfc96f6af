// parallel_for on TBB with a fixed chunk list.
#include "core/parallel.h"

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <xmmintrin.h>

#include <algorithm>
#include <memory>
#include <mutex>

namespace unislam {
namespace {
std::mutex g_mutex;
std::unique_ptr<tbb::global_control> g_control;
int g_threads = 0;
}  // namespace

void set_num_threads(int n) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (n <= 0) {  // TBB's default concurrency (all hardware threads)
    g_control.reset();
    g_threads = 0;
    return;
  }
  g_threads = n;
  g_control = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<size_t>(g_threads));
}

ScopedThreadCount::ScopedThreadCount(int n) {
  if (n <= 0) return;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    saved_ = g_threads;
  }
  active_ = true;
  set_num_threads(n);
}

ScopedThreadCount::~ScopedThreadCount() {
  if (active_) set_num_threads(saved_);
}

int num_threads() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_threads > 0) return g_threads;
  return std::max(1, tbb::info::default_concurrency());
}

// Flush-to-zero and denormals-are-zero (MXCSR bits 15 and 6). Libraries may leave either set on
// pool threads (Embree recommends both), so a fixed mode while our code runs keeps results
// independent of what ran earlier in the process.
constexpr unsigned kFtzDaz = 0x8040u;

ScopedDeterministicFpMode::ScopedDeterministicFpMode() : saved_csr_(_mm_getcsr()) { _mm_setcsr(saved_csr_ | kFtzDaz); }
ScopedDeterministicFpMode::~ScopedDeterministicFpMode() { _mm_setcsr(saved_csr_); }

void parallel_for(int64_t begin, int64_t end, int64_t grain,
                  const std::function<void(int64_t, int64_t, int64_t)>& fn) {
  if (end <= begin) return;
  if (grain < 1) grain = 1;
  const int64_t chunks = parallel_chunk_count(begin, end, grain);
  if (chunks == 1 || num_threads() == 1) {
    ScopedDeterministicFpMode fp_mode;
    for (int64_t c = 0; c < chunks; ++c) fn(begin + c * grain, std::min(end, begin + (c + 1) * grain), c);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<int64_t>(0, chunks, 1),
      [&](const tbb::blocked_range<int64_t>& r) {
        ScopedDeterministicFpMode fp_mode;
        for (int64_t c = r.begin(); c < r.end(); ++c)
          fn(begin + c * grain, std::min(end, begin + (c + 1) * grain), c);
      },
      tbb::simple_partitioner());
}

}  // namespace unislam
