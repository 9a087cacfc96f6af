// Seeded RNG (determinism, fork independence, loose moment checks that cannot flake with a fixed
// seed) and parallel_for (exact coverage, deterministic chunk boundaries for 1 and 2 threads).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <tuple>

#include <xmmintrin.h>

#include "core/parallel.h"
#include "core/rng.h"

namespace unislam {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(1234), b(1234), c(1235);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differ += x != c.next_u64();
  }
  EXPECT_EQ(differ, 1000);
  // Reseeding restarts the stream; state() / set_state() resume it mid-way (normals included).
  Rng r(7);
  const double first = r.uniform();
  r.normal();
  const Rng::State saved = r.state();
  const double n1 = r.normal(), n2 = r.normal(), u1 = r.uniform();
  r.set_state(saved);
  EXPECT_EQ(r.normal(), n1);
  EXPECT_EQ(r.normal(), n2);
  EXPECT_EQ(r.uniform(), u1);
  r.reseed(7);
  EXPECT_EQ(r.uniform(), first);
}

TEST(Rng, KnownFirstValuesArePlatformIndependent) {
  // xoshiro256** seeded by splitmix64 is fully specified; recompute the first output by hand
  // from the reference algorithms (Vigna) to pin the stream across compilers.
  uint64_t x = 42;
  auto splitmix = [&x]() {
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  uint64_t s[4];
  for (auto& v : s) v = splitmix();
  auto rotl = [](uint64_t v, int k) { return (v << k) | (v >> (64 - k)); };
  const uint64_t want = rotl(s[1] * 5, 7) * 9;
  Rng r(42);
  EXPECT_EQ(r.next_u64(), want);
}

TEST(Rng, ForksAreDeterministicAndIndependent) {
  const Rng parent(99);
  Rng f0 = parent.fork(0), f0b = parent.fork(0), f1 = parent.fork(1);
  Rng p = parent;
  int same01 = 0, same_parent = 0;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t a = f0.next_u64();
    EXPECT_EQ(a, f0b.next_u64());
    same01 += a == f1.next_u64();
    same_parent += a == p.next_u64();
  }
  EXPECT_EQ(same01, 0);
  EXPECT_EQ(same_parent, 0);
  // Independence (loosely): the correlation of two forks' uniforms is near 0.
  Rng g0 = parent.fork(5), g1 = parent.fork(6);
  const int n = 20000;
  double sxy = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
  for (int i = 0; i < n; ++i) {
    const double x = g0.uniform(), y = g1.uniform();
    sx += x, sy += y, sxy += x * y, sxx += x * x, syy += y * y;
  }
  const double cov = sxy / n - (sx / n) * (sy / n);
  const double corr = cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
  EXPECT_LT(std::abs(corr), 0.05);  // 7 standard errors (1/sqrt(n) = 0.007)
  // Forking does not advance the parent.
  Rng q = parent, q2 = parent;
  (void)q.fork(3);
  EXPECT_EQ(q.next_u64(), q2.next_u64());
}

TEST(Rng, UniformAndNormalMomentsRoughlyRight) {
  // Bounds are ~10 standard errors wide: with a fixed seed the test is deterministic, and it
  // still catches a wrong scale, offset or a broken generator.
  Rng rng(2024);
  const int n = 100000;
  double s = 0, ss = 0, mn = 1, mx = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u, ss += u * u;
    mn = std::min(mn, u), mx = std::max(mx, u);
  }
  EXPECT_NEAR(s / n, 0.5, 0.01);                            // se 0.0009
  EXPECT_NEAR(ss / n - (s / n) * (s / n), 1.0 / 12, 0.005);  // se 0.0003
  EXPECT_LT(mn, 1e-3);
  EXPECT_GT(mx, 1 - 1e-3);
  double ns = 0, nss = 0, n4 = 0;
  int within1 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.normal();
    ns += z, nss += z * z, n4 += z * z * z * z;
    within1 += std::abs(z) < 1;
  }
  EXPECT_NEAR(ns / n, 0.0, 0.03);       // se 0.003
  EXPECT_NEAR(nss / n, 1.0, 0.05);      // se 0.0045
  EXPECT_NEAR(n4 / n, 3.0, 0.3);        // kurtosis 3, se ~0.03
  EXPECT_NEAR(within1 / double(n), 0.6827, 0.015);
  // Ranges and integers.
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const uint64_t k = rng.uniform_int(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 600);  // se ~93
  for (int i = 0; i < 1000; ++i) {
    const double v = rng.uniform(-2.0, 3.0);
    ASSERT_GE(v, -2.0);
    ASSERT_LT(v, 3.0);
    const float f = rng.uniformf();
    ASSERT_GE(f, 0.0f);
    ASSERT_LT(f, 1.0f);
  }
}

// Runs parallel_for with `threads` workers and returns each chunk's (begin, end) by index.
std::vector<std::pair<int64_t, int64_t>> chunks_with(int threads, int64_t begin, int64_t end, int64_t grain,
                                                     std::vector<int>* visits) {
  set_num_threads(threads);
  EXPECT_EQ(num_threads(), threads);
  const int64_t n_chunks = parallel_chunk_count(begin, end, grain);
  std::vector<std::pair<int64_t, int64_t>> chunks(n_chunks, {-1, -1});
  std::vector<std::atomic<int>> count(std::max<int64_t>(0, end - begin));
  std::atomic<int> calls{0};
  parallel_for(begin, end, grain, [&](int64_t lo, int64_t hi, int64_t index) {
    ++calls;
    ASSERT_GE(index, 0);
    ASSERT_LT(index, n_chunks);
    chunks[index] = {lo, hi};
    for (int64_t i = lo; i < hi; ++i) ++count[i - begin];
  });
  EXPECT_EQ(calls.load(), n_chunks);
  visits->assign(count.size(), 0);
  for (size_t i = 0; i < count.size(); ++i) (*visits)[i] = count[i].load();
  set_num_threads(0);
  return chunks;
}

TEST(Parallel, CoversTheRangeExactlyOnceWithDeterministicChunks) {
  struct Case {
    int64_t begin, end, grain;
  };
  for (const Case& c : {Case{0, 1000, 64}, Case{-37, 1000, 1}, Case{5, 6, 100}, Case{10, 10, 4}, Case{3, 1, 4},
                        Case{0, 129, 0}, Case{0, 100000, 1024}}) {
    std::vector<int> v1, v2;
    const auto c1 = chunks_with(1, c.begin, c.end, c.grain, &v1);
    const auto c2 = chunks_with(2, c.begin, c.end, c.grain, &v2);
    EXPECT_EQ(c1, c2);
    for (int v : v1) ASSERT_EQ(v, 1);
    for (int v : v2) ASSERT_EQ(v, 1);
    // Boundaries are exactly [begin + k grain, min(end, begin + (k + 1) grain)).
    const int64_t g = std::max<int64_t>(1, c.grain);
    ASSERT_EQ(static_cast<int64_t>(c1.size()), c.end > c.begin ? (c.end - c.begin + g - 1) / g : 0);
    for (size_t k = 0; k < c1.size(); ++k) {
      EXPECT_EQ(c1[k].first, c.begin + static_cast<int64_t>(k) * g);
      EXPECT_EQ(c1[k].second, std::min(c.end, c.begin + static_cast<int64_t>(k + 1) * g));
    }
  }
}

TEST(Parallel, PerChunkReductionIsIdenticalForAnyThreadCount) {
  // Summing doubles per chunk and then in chunk order gives bit-identical results regardless of
  // scheduling: the reason the chunks are static.
  Rng rng(5);
  std::vector<double> x(50000);
  for (double& v : x) v = rng.normal() * 1e6;
  auto reduce = [&](int threads) {
    set_num_threads(threads);
    std::vector<double> partial(parallel_chunk_count(0, x.size(), 777), 0.0);
    parallel_for(0, x.size(), 777, [&](int64_t lo, int64_t hi, int64_t k) {
      for (int64_t i = lo; i < hi; ++i) partial[k] += x[i];
    });
    double s = 0;
    for (double p : partial) s += p;
    set_num_threads(0);
    return s;
  };
  const double s1 = reduce(1);
  EXPECT_EQ(reduce(2), s1);
  EXPECT_EQ(reduce(2), s1);
}

// The flush-to-zero guard sets FTZ and DAZ inside and restores the caller's mode exactly; a
// parallel_for leaves the calling thread's mode as it found it (on the serial path too), and
// inside its chunks a denormal product flushes to zero.
TEST(Parallel, FlushToZeroIsScopedAndRestored) {
  const unsigned before = _mm_getcsr();
  _mm_setcsr(before & ~0x8040u);
  const unsigned plain = _mm_getcsr();
  {
    ScopedDeterministicFpMode fp;
    EXPECT_EQ(_mm_getcsr() & 0x8040u, 0x8040u);
  }
  EXPECT_EQ(_mm_getcsr(), plain);
  volatile float tiny = 1e-30f;
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    std::atomic<int> flushed{0};
    parallel_for(0, 8, 1, [&](int64_t, int64_t, int64_t) {
      const float p = tiny * 1e-10f;  // 1e-40: a float denormal, flushed under FTZ
      if (p == 0.0f) ++flushed;
    });
    EXPECT_EQ(flushed.load(), 8) << threads;
    EXPECT_EQ(_mm_getcsr(), plain) << threads;
  }
  const float outside = tiny * 1e-10f;
  EXPECT_GT(outside, 0.0f);  // denormals survive outside the guard
  set_num_threads(0);
  _mm_setcsr(before);
}

// The scoped thread count applies inside and gives back the previous explicit count or the
// default; n <= 0 leaves the count alone.
TEST(Parallel, ScopedThreadCountRestoresThePreviousCount) {
  set_num_threads(3);
  {
    ScopedThreadCount t(2);
    EXPECT_EQ(num_threads(), 2);
  }
  EXPECT_EQ(num_threads(), 3);
  {
    ScopedThreadCount t(0);
    EXPECT_EQ(num_threads(), 3);
  }
  set_num_threads(0);
  const int all = num_threads();
  {
    ScopedThreadCount t(1);
    EXPECT_EQ(num_threads(), 1);
  }
  EXPECT_EQ(num_threads(), all);
}

}  // namespace
}  // namespace unislam
