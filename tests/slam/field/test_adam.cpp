// Adam: dense against a scalar reference; sparse equals dense on rows touched every step, leaves
// untouched rows alone and keeps per-row step counts.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "core/rng.h"
#include "slam/field/adam.h"

namespace unislam::field {
namespace {

TEST(Adam, DenseMatchesReference) {
  AdamGroupConfig cfg{0.01, 0.9, 0.99, 1e-8};
  const int n = 10;
  std::vector<double> p(n + 4, 0.5), g(n + 4, 0.0);
  DenseAdam<double> adam(2, 2 + n, cfg);
  std::vector<double> rp(n, 0.5), m(n, 0), v(n, 0);
  Rng rng(1);
  for (int step = 1; step <= 20; ++step) {
    for (int i = 0; i < n; ++i) g[2 + i] = rng.normal();
    for (int i = 0; i < n; ++i) {
      const double gi = g[2 + i];
      m[i] = 0.9 * m[i] + 0.1 * gi;
      v[i] = 0.99 * v[i] + 0.01 * gi * gi;
      const double mh = m[i] / (1 - std::pow(0.9, step)), vh = v[i] / (1 - std::pow(0.99, step));
      rp[i] -= 0.01 * mh / (std::sqrt(vh) + 1e-8);
    }
    g[0] = g[1] = 7;  // outside the view: untouched
    adam.step(p.data(), g.data());
    for (int i = 0; i < n; ++i) {
      ASSERT_NEAR(p[2 + i], rp[i], 1e-12);
      ASSERT_EQ(g[2 + i], 0.0);
    }
    EXPECT_EQ(p[0], 0.5);
    EXPECT_EQ(g[0], 7.0);
  }
}

TEST(Adam, SparseEqualsDenseOnTouchedRowsAndSkipsOthers) {
  AdamGroupConfig cfg{0.05, 0.9, 0.99, 1e-15};
  const int rows = 50, rs = 2;
  std::vector<double> ps(rows * rs, 0.1), gs(rows * rs, 0.0), pd = ps, gd = gs;
  SparseAdam<double> sparse(0, rows, rs, cfg);
  DenseAdam<double> dense(0, 2 * rs, cfg);  // rows 0 and 1 only
  TouchedRows touched;
  touched.reset(rows);
  Rng rng(4);
  for (int step = 0; step < 15; ++step) {
    for (int r : {0, 1}) {
      for (int f = 0; f < rs; ++f) gs[r * rs + f] = gd[r * rs + f] = rng.normal();
      touched.mark(r);
    }
    if (step % 3 == 0) {  // row 7 touched every third step
      gs[7 * rs] = 1.0;
      touched.mark(7);
    }
    sparse.step(ps.data(), gs.data(), &touched);
    dense.step(pd.data(), gd.data());
    for (int k = 0; k < 2 * rs; ++k) ASSERT_NEAR(ps[k], pd[k], 1e-12);
    EXPECT_EQ(touched.count(), 0);
  }
  EXPECT_EQ(sparse.row_steps(0), 15u);
  EXPECT_EQ(sparse.row_steps(7), 5u);
  EXPECT_EQ(sparse.row_steps(8), 0u);
  EXPECT_EQ(ps[8 * rs], 0.1);
  // Row 7 saw constant gradient 1 five times: Adam with bias correction moves lr each step.
  EXPECT_NEAR(ps[7 * rs], 0.1 - 5 * 0.05, 1e-9);
  EXPECT_EQ(ps[7 * rs + 1], 0.1);  // zero gradient component: m = 0, no move
}

// Float rows of two values take a vector path on AVX-512 (8 rows per vector, masked by the
// touched bits): against a per-row scalar reference of lazy Adam on a table of three levels
// with dense words (every row touched), sparse words, empty words and rows whose step counts
// differ, every parameter, gradient and step count is the same bit for bit (the same operations,
// fused multiply-adds written out, in the same order).
TEST(Adam, SparseFloatRowsOfTwoMatchScalarReference) {
  const AdamGroupConfig cfg{0.05, 0.9, 0.99, 1e-15};
  const int rs = 2;
  const std::vector<int64_t> level_begin = {0, 128, 320, 1024};
  const int64_t rows = level_begin.back();
  std::vector<float> p(rows * rs), g(rows * rs, 0.0f);
  Rng rng(11);
  for (float& x : p) x = static_cast<float>(rng.uniform(-1e-2, 1e-2));
  std::vector<float> rp = p, rm(rows * rs, 0.0f), rv(rows * rs, 0.0f);
  std::vector<uint32_t> rk(rows, 0);
  SparseAdam<float> adam(0, rows, rs, cfg);
  TouchedRows touched;
  touched.reset(rows, level_begin);
  const float b1 = 0.9f, b2 = 0.99f, eps = 1e-15f;
  for (int step = 0; step < 12; ++step) {
    std::vector<char> mark(rows, 0);
    for (int64_t r = 0; r < 128; ++r) mark[r] = 1;                            // dense level
    for (int64_t r = 128; r < 320; ++r) mark[r] = rng.uniform(0, 1) < 0.3;   // sparse level
    for (int64_t r = 320 + 64 * (step % 3); r < 320 + 64 * (step % 3) + 64; ++r) mark[r] = 1;
    mark[1023] = step % 2;  // the last row of the table
    std::vector<float> gg(rows * rs, 0.0f);
    for (int64_t r = 0; r < rows; ++r) {
      if (!mark[r]) continue;
      touched.mark(static_cast<uint32_t>(r));
      for (int f = 0; f < rs; ++f) g[r * rs + f] = gg[r * rs + f] = static_cast<float>(rng.normal());
    }
    adam.step(p.data(), g.data(), &touched);
    for (int64_t r = 0; r < rows; ++r) {
      if (!mark[r]) continue;
      const uint32_t k = ++rk[r];
      const float lr_k = static_cast<float>(0.05 / (1.0 - std::pow(0.9, k)));
      const float iv_k = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(0.99, k)));
      for (int f = 0; f < rs; ++f) {
        const int64_t i = r * rs + f;
        // Written with explicit fused multiply-adds, as the optimiser documents.
        rm[i] = std::fma(b1, rm[i], (1.0f - b1) * gg[i]);
        rv[i] = std::fma(b2, rv[i], ((1.0f - b2) * gg[i]) * gg[i]);
        rp[i] = rp[i] - (lr_k * rm[i]) / std::fma(std::sqrt(rv[i]), iv_k, eps);
      }
    }
    for (int64_t i = 0; i < rows * rs; ++i) {
      ASSERT_EQ(p[i], rp[i]) << "step " << step << " value " << i;
      ASSERT_EQ(g[i], 0.0f) << "step " << step << " value " << i;
    }
    for (int64_t r = 0; r < rows; ++r) ASSERT_EQ(adam.row_steps(r), rk[r]) << "row " << r;
    EXPECT_EQ(touched.count(), 0);
  }
}

// The bias-correction tables are sized from a bound on the step counts (each call adds at most
// one); a state read back from a stream continues with the counts it holds.
TEST(Adam, SparseStateRoundTripContinuesTheCounts) {
  const AdamGroupConfig cfg{0.05, 0.9, 0.99, 1e-15};
  const int64_t rows = 64;
  std::vector<float> pa(rows * 2, 0.1f), ga(rows * 2, 0.0f);
  SparseAdam<float> a(0, rows, 2, cfg);
  TouchedRows touched;
  touched.reset(rows);
  for (int step = 0; step < 30; ++step) {
    ga[0] = 1.0f;
    touched.mark(0);
    a.step(pa.data(), ga.data(), &touched);
  }
  std::stringstream ss;
  a.write(ss);
  SparseAdam<float> b(0, rows, 2, cfg);
  ASSERT_TRUE(b.read(ss));
  std::vector<float> pb = pa, gb = ga;
  for (int step = 0; step < 5; ++step) {
    ga[0] = gb[0] = -0.5f;
    touched.mark(0);
    a.step(pa.data(), ga.data(), &touched);
    touched.mark(0);
    b.step(pb.data(), gb.data(), &touched);
    ASSERT_EQ(pa[0], pb[0]);
  }
  EXPECT_EQ(b.row_steps(0), 35u);
}

TEST(Adam, ConfigValidation) {
  const AdamGroupConfig bad_lr{-1, 0.9, 0.99, 1e-8}, bad_beta{0.1, 1.0, 0.99, 1e-8},
      good{0.1, 0.9, 0.99, 1e-8};
  EXPECT_NE(bad_lr.Check().message().find("lr"), std::string::npos);
  EXPECT_NE(bad_beta.Check().message().find("beta1"), std::string::npos);
  EXPECT_TRUE(good.Check().ok());
  EXPECT_FALSE(bad_lr.Check().ok());
}

}  // namespace
}  // namespace unislam::field
