// Adam: dense against a scalar reference; sparse equals dense on rows touched every step, leaves
// untouched rows alone and keeps per-row step counts.
#include <gtest/gtest.h>

#include <cmath>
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
