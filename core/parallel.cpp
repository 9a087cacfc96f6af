// parallel_for on TBB with a fixed chunk list (on threads of its own under ThreadSanitizer).
#include "core/parallel.h"

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <xmmintrin.h>

#include <algorithm>
#include <memory>
#include <mutex>

// ThreadSanitizer builds (ci/tsan.sh) run the chunks on threads of their own instead of TBB's.
// TSan instruments our code and TBB's header templates (the range splitting, the task objects)
// but not the scheduler in libtbb that hands those objects between workers, so every parallel_for
// showed as hundreds of races inside TBB's own code; a suppression wide enough to hide them
// would match every stack under parallel_for and hide real races between chunks too. Here the
// ordering (thread start and join, an atomic chunk counter) is visible to TSan, so chunks that
// race with each other or with the caller are still reported. Same chunks, same results.
#if defined(__SANITIZE_THREAD__)
#define UNISLAM_PARALLEL_FOR_OWN_THREADS 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define UNISLAM_PARALLEL_FOR_OWN_THREADS 1
#endif
#endif
#ifdef UNISLAM_PARALLEL_FOR_OWN_THREADS
#include <atomic>
#include <exception>
#include <thread>
#include <vector>
#endif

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
#ifdef UNISLAM_PARALLEL_FOR_OWN_THREADS
  // The caller and num_threads() - 1 threads take chunks in turn; the first exception is
  // rethrown once all have stopped, as tbb::parallel_for does.
  std::atomic<int64_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto work = [&] {
    ScopedDeterministicFpMode fp_mode;
    try {
      for (int64_t c; (c = next.fetch_add(1)) < chunks;) fn(begin + c * grain, std::min(end, begin + (c + 1) * grain), c);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = chunks;
    }
  };
  std::vector<std::thread> pool;
  for (int64_t t = 1; t < std::min<int64_t>(num_threads(), chunks); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
#else
  tbb::parallel_for(
      tbb::blocked_range<int64_t>(0, chunks, 1),
      [&](const tbb::blocked_range<int64_t>& r) {
        ScopedDeterministicFpMode fp_mode;
        for (int64_t c = r.begin(); c < r.end(); ++c)
          fn(begin + c * grain, std::min(end, begin + (c + 1) * grain), c);
      },
      tbb::simple_partitioner());
#endif
}

}  // namespace unislam
