// Hash grid: brute-force oracle (a direct per-point implementation written here), level layout,
// and central finite differences w.r.t. table entries and positions on dense and hashed levels.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <set>
#include <vector>

#include "core/rng.h"
#include "slam/field/hash_grid.h"
#include "tests/support/gradient_check.h"

namespace unislam::field {
namespace {

HashGridConfig small_config() {
  HashGridConfig c;
  c.levels = 8;
  c.features_per_level = 2;
  c.log2_table_size = 12;  // 4096 rows: levels up to 15^3 dense, the rest hashed
  c.base_resolution = 4;
  c.finest_resolution = 64;
  c.init_range = 1.0;
  return c;
}

// Oracle: Instant-NGP encoding of one point, straight from the definition.
std::vector<double> oracle_features(const HashGridConfig& c, const std::vector<double>& table,
                                    double p[3]) {
  std::vector<double> out;
  const double b = std::exp((std::log(double(c.finest_resolution)) - std::log(double(c.base_resolution))) /
                            (c.levels - 1));
  size_t offset = 0;
  const uint64_t T = uint64_t{1} << c.log2_table_size;
  for (int l = 0; l < c.levels; ++l) {
    const double scale = c.base_resolution * std::pow(b, l);
    const uint64_t v = static_cast<uint64_t>(std::ceil(scale - 1e-9)) + 1;
    const bool dense = v * v * v <= T;
    const uint64_t rows = dense ? v * v * v : T;
    int cell[3];
    double frac[3];
    for (int a = 0; a < 3; ++a) {
      const double x = std::min(std::max(p[a], 0.0), 1.0) * scale;
      cell[a] = std::min(static_cast<int>(std::floor(x)), static_cast<int>(v) - 2);
      frac[a] = x - cell[a];
    }
    for (int f = 0; f < c.features_per_level; ++f) {
      double acc = 0;
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const uint64_t ix = cell[0] + dx, iy = cell[1] + dy, iz = cell[2] + dz;
            uint64_t row;
            if (dense) {
              row = ix + v * iy + v * v * iz;
            } else {
              const uint32_t h = static_cast<uint32_t>(ix) ^ (static_cast<uint32_t>(iy) * 2654435761u) ^
                                 (static_cast<uint32_t>(iz) * 805459861u);
              row = h % T;
            }
            const double w = (dx ? frac[0] : 1 - frac[0]) * (dy ? frac[1] : 1 - frac[1]) *
                             (dz ? frac[2] : 1 - frac[2]);
            acc += w * table[(offset + row) * c.features_per_level + f];
          }
      out.push_back(acc);
    }
    offset += (rows + 63) / 64 * 64;  // levels start on 64-row boundaries
  }
  return out;
}

TEST(HashGrid, LayoutHasDenseThenHashedLevels) {
  const HashGridConfig c = small_config();
  HashGrid<float> g(c);
  EXPECT_TRUE(g.level_dense(0));
  EXPECT_FALSE(g.level_dense(c.levels - 1));
  EXPECT_NEAR(g.level_scale(0), 4.0, 1e-12);
  EXPECT_NEAR(g.level_scale(c.levels - 1), 64.0, 1e-9);
  int64_t end = 0;
  for (int l = 0; l < c.levels; ++l) {
    EXPECT_EQ(g.level_row_offset(l) % 64, 0);  // word-aligned for the touched bitset
    EXPECT_GE(g.level_row_offset(l), end);
    EXPECT_LT(g.level_row_offset(l), end + 64);
    EXPECT_LE(g.level_rows(l), 4096);
    end = g.level_row_offset(l) + g.level_rows(l);
  }
  EXPECT_GE(g.num_rows(), end);
  EXPECT_EQ(finest_resolution_for(3.2, 0.01), 320);
  EXPECT_EQ(finest_resolution_for(0.1, 0.01), 16);  // never below the base resolution
  // Beyond int the ratio saturates (casting it was undefined behaviour, found by fuzz_checkpoint),
  // and Check() refuses a resolution the grid cannot index.
  EXPECT_EQ(finest_resolution_for(1e200, 1e-6), std::numeric_limits<int>::max());
  HashGridConfig big = small_config();
  big.finest_resolution = kMaxHashResolution + 1;
  EXPECT_EQ(big.Check().message(), "finest_resolution must be <= 1048576 (cells per side of the finest level), got 1048577");
  big.base_resolution = big.finest_resolution;
  EXPECT_EQ(big.Check().message(), "base_resolution must be <= 1048576");
}

TEST(HashGrid, ForwardMatchesBruteForceOracle) {
  const HashGridConfig c = small_config();
  HashGrid<float> g(c);
  Rng rng(3);
  std::vector<float> table(g.num_params());
  g.init_params(table.data(), rng);
  std::vector<double> table_d(table.begin(), table.end());
  const int n = 500;
  std::vector<float> px(n), py(n), pz(n);
  for (int i = 0; i < n; ++i) {
    px[i] = static_cast<float>(rng.uniform(-0.05, 1.05));  // includes clamped positions
    py[i] = static_cast<float>(rng.uniform());
    pz[i] = static_cast<float>(rng.uniform());
  }
  px[0] = 1.0f;  // the upper face itself
  py[1] = 0.0f;
  const int K = g.feature_dim();
  std::vector<float> feats(K * n);
  g.forward(table.data(), px.data(), py.data(), pz.data(), n, feats.data(), n);
  for (int i = 0; i < n; ++i) {
    double p[3] = {px[i], py[i], pz[i]};
    const std::vector<double> ref = oracle_features(c, table_d, p);
    for (int k = 0; k < K; ++k) ASSERT_NEAR(feats[k * n + i], ref[k], 1e-5) << "sample " << i << " feature " << k;
  }
}

TEST(HashGrid, TableGradientMatchesFiniteDifferences) {
  const HashGridConfig c = small_config();
  HashGrid<double> g(c);
  Rng rng(5);
  std::vector<double> table(g.num_params());
  g.init_params(table.data(), rng);
  const int n = 64, K = g.feature_dim();
  std::vector<double> px(n), py(n), pz(n), coef(K * n);
  for (int i = 0; i < n; ++i) px[i] = rng.uniform(), py[i] = rng.uniform(), pz[i] = rng.uniform();
  for (auto& v : coef) v = rng.normal();
  auto loss = [&](const std::vector<double>& tb) {
    std::vector<double> f(K * n);
    g.forward(tb.data(), px.data(), py.data(), pz.data(), n, f.data(), n);
    double s = 0;
    for (int k = 0; k < K * n; ++k) s += coef[k] * f[k];
    return s;
  };
  std::vector<double> grad(g.num_params(), 0.0);
  TouchedRows touched = g.make_touched();
  g.backward(px.data(), py.data(), pz.data(), n, coef.data(), n, 0, c.levels, grad.data(), &touched);
  // Touched rows are exactly the rows with a gradient (plus possibly exact cancellations).
  int64_t nonzero_rows = 0;
  for (int64_t r = 0; r < g.num_rows(); ++r) {
    bool nz = false;
    for (int f = 0; f < c.features_per_level; ++f) nz |= grad[r * c.features_per_level + f] != 0;
    nonzero_rows += nz;
    if (nz) {
      EXPECT_TRUE(touched.has(static_cast<uint32_t>(r))) << r;
    }
  }
  EXPECT_GE(touched.count(), nonzero_rows);
  EXPECT_LE(touched.count(), int64_t{8} * n * c.levels);
  bool saw_dense = false, saw_hashed = false;
  test::GradientCheckOptions fd;  // every 7th touched row of each level, every feature
  fd.step = 1e-4;
  fd.abs_tol = fd.rel_tol = 1e-8;
  for (int l = 0; l < c.levels; ++l) {
    const std::vector<uint32_t> level_rows = touched.level_rows(l);
    for (uint32_t row : level_rows) {
      ASSERT_GE(row, g.level_row_offset(l));
      ASSERT_LT(row, g.level_row_offset(l) + g.level_rows(l));
    }
    for (size_t j = 0; j < level_rows.size(); j += 7) {
      for (int f = 0; f < c.features_per_level; ++f) fd.indices.push_back(int64_t{level_rows[j]} * c.features_per_level + f);
      (g.level_dense(l) ? saw_dense : saw_hashed) = true;
    }
  }
  EXPECT_TRUE(saw_dense);
  EXPECT_TRUE(saw_hashed);
  const test::GradientCheckResult check = test::check_gradient(loss, table, grad, fd);
  EXPECT_TRUE(test::GradientMatches(check)) << "table entry " << check.worst_index << " (row "
                                            << check.worst_index / c.features_per_level << ")";
  EXPECT_GT(check.checked, 50);
  touched.clear();
  EXPECT_EQ(touched.count(), 0);
  for (uint64_t w : touched.bits) ASSERT_EQ(w, 0u);
}

TEST(HashGrid, SpatialGradientMatchesFiniteDifferences) {
  for (int level_pick : {0, 1}) {  // 0: only dense levels active, 1: only hashed levels
    const HashGridConfig c = small_config();
    HashGrid<double> g(c);
    Rng rng(7 + level_pick);
    std::vector<double> table(g.num_params());
    g.init_params(table.data(), rng);
    const int n = 40, K = g.feature_dim();
    std::vector<double> px(n), py(n), pz(n), coef(K * n, 0.0);
    for (int i = 0; i < n; ++i)
      px[i] = rng.uniform(0.02, 0.98), py[i] = rng.uniform(0.02, 0.98), pz[i] = rng.uniform(0.02, 0.98);
    for (int l = 0; l < c.levels; ++l) {
      if (g.level_dense(l) != (level_pick == 0)) continue;
      for (int f = 0; f < c.features_per_level; ++f)
        for (int i = 0; i < n; ++i) coef[(l * c.features_per_level + f) * n + i] = rng.normal();
    }
    std::vector<double> feats(K * n), jac(3 * K * n), dpx(n), dpy(n), dpz(n);
    g.forward(table.data(), px.data(), py.data(), pz.data(), n, feats.data(), n, jac.data());
    g.spatial_backward(jac.data(), coef.data(), n, n, dpx.data(), dpy.data(), dpz.data(), false);
    auto loss_at = [&](int i, int axis, double delta) {
      double p[3] = {px[i], py[i], pz[i]};
      p[axis] += delta;
      std::vector<double> f(K);
      g.forward(table.data(), &p[0], &p[1], &p[2], 1, f.data(), 1);
      double s = 0;
      for (int k = 0; k < K; ++k) s += coef[k * n + i] * f[k];
      return s;
    };
    // Entry 3 i + a: sample i, axis a.
    test::GradientCheckOptions fd;
    fd.step = 1e-7;
    fd.abs_tol = fd.rel_tol = 1e-5;
    const test::GradientCheckResult check = test::check_partials(
        3 * n, [&](int64_t k, double delta) { return loss_at(k / 3, k % 3, delta); },
        [&](int64_t k) { return (k % 3 == 0 ? dpx : k % 3 == 1 ? dpy : dpz)[k / 3]; }, fd);
    EXPECT_TRUE(test::GradientMatches(check)) << "sample " << check.worst_index / 3 << " axis "
                                              << check.worst_index % 3 << ", level pick " << level_pick;
    EXPECT_EQ(check.checked, 3 * n);
  }
}

// The float path (AVX-512 gathers where available) against the double path, features and
// Jacobian, on dense and hashed levels, with a batch size that leaves a scalar tail.
TEST(HashGrid, FloatPathMatchesDoublePath) {
  const HashGridConfig c = small_config();
  HashGrid<float> gf(c);
  HashGrid<double> gd(c);
  Rng rng(13);
  std::vector<float> tf(gf.num_params());
  gf.init_params(tf.data(), rng);
  std::vector<double> td(tf.begin(), tf.end());
  const int n = 203, K = gf.feature_dim();
  std::vector<float> px(n), py(n), pz(n);
  std::vector<double> qx(n), qy(n), qz(n);
  for (int i = 0; i < n; ++i) {
    px[i] = static_cast<float>(rng.uniform(-0.1, 1.1));
    py[i] = static_cast<float>(rng.uniform());
    pz[i] = static_cast<float>(rng.uniform());
    qx[i] = px[i], qy[i] = py[i], qz[i] = pz[i];
  }
  std::vector<float> ff(K * n), jf(3 * K * n);
  std::vector<double> fd(K * n), jd(3 * K * n);
  gf.forward(tf.data(), px.data(), py.data(), pz.data(), n, ff.data(), n, jf.data());
  gd.forward(td.data(), qx.data(), qy.data(), qz.data(), n, fd.data(), n, jd.data());
  for (int k = 0; k < K * n; ++k) ASSERT_NEAR(ff[k], fd[k], 1e-5) << k;
  // Jacobian entries scale with the level resolution (up to 64 here).
  for (int k = 0; k < 3 * K * n; ++k) ASSERT_NEAR(jf[k], jd[k], 1e-3 * (1 + std::abs(jd[k]))) << k;
}

// The float scatter (vectorised where the CPU has AVX-512) against the double path: the same
// gradient within float rounding and exactly the same touched rows, on a sample count that is
// not a multiple of the vector block, with positions outside the box and a run of samples whose
// upstream gradient is zero (they must touch nothing).
TEST(HashGrid, FloatBackwardMatchesDoubleBackward) {
  const HashGridConfig c = small_config();
  HashGrid<float> gf(c);
  HashGrid<double> gd(c);
  Rng rng(17);
  const int n = 203, K = gf.feature_dim();
  std::vector<float> px(n), py(n), pz(n), cf(K * n);
  std::vector<double> qx(n), qy(n), qz(n), cd(K * n);
  for (int i = 0; i < n; ++i) {
    px[i] = static_cast<float>(rng.uniform(-0.1, 1.1));
    py[i] = static_cast<float>(rng.uniform());
    pz[i] = static_cast<float>(rng.uniform(0, 1.05));
    qx[i] = px[i], qy[i] = py[i], qz[i] = pz[i];
  }
  for (int k = 0; k < K; ++k)
    for (int i = 0; i < n; ++i) {
      // Samples 40..90 have no gradient at all; sample 7 has one in feature 1 of each level only.
      const bool zero = (i >= 40 && i < 90) || (i == 7 && k % 2 == 0);
      cf[k * n + i] = zero ? 0.f : static_cast<float>(rng.normal());
      cd[k * n + i] = cf[k * n + i];
    }
  std::vector<float> grad_f(gf.num_params(), 0.f);
  std::vector<double> grad_d(gd.num_params(), 0.0);
  TouchedRows tf = gf.make_touched(), td = gd.make_touched();
  gf.backward(px.data(), py.data(), pz.data(), n, cf.data(), n, 0, c.levels, grad_f.data(), &tf);
  gd.backward(qx.data(), qy.data(), qz.data(), n, cd.data(), n, 0, c.levels, grad_d.data(), &td);
  ASSERT_EQ(tf.bits, td.bits);
  EXPECT_GT(tf.count(), 1000);
  for (size_t k = 0; k < grad_d.size(); ++k) ASSERT_NEAR(grad_f[k], grad_d[k], 2e-5 * (1 + std::abs(grad_d[k]))) << k;
  // Samples without gradient touch nothing: the same call on them alone leaves the set empty.
  TouchedRows t0 = gf.make_touched();
  std::vector<float> g0(gf.num_params(), 0.f);
  gf.backward(px.data() + 40, py.data() + 40, pz.data() + 40, 50, cf.data() + 40, n, 0, c.levels, g0.data(), &t0);
  EXPECT_EQ(t0.count(), 0);
  for (float v : g0) ASSERT_EQ(v, 0.f);
}

TEST(HashGrid, ClampedAxisHasZeroSpatialGradient) {
  HashGrid<double> g(small_config());
  Rng rng(9);
  std::vector<double> table(g.num_params());
  g.init_params(table.data(), rng);
  const int K = g.feature_dim();
  double px = 1.3, py = 0.5, pz = -0.2;
  std::vector<double> f(K), jac(3 * K);
  g.forward(table.data(), &px, &py, &pz, 1, f.data(), 1, jac.data());
  for (int k = 0; k < K; ++k) {
    EXPECT_EQ(jac[0 * K + k], 0.0);
    EXPECT_EQ(jac[2 * K + k], 0.0);
  }
}

// Non-finite positions (a NaN pose or depth upstream) in every path: the scalar kernels (double,
// and float with F = 1 or 4), the AVX-512 kernels where compiled (float, F = 2: 16-sample blocks,
// the tail of the batch scalar), forward, tiled forward, Jacobian, backward and the spatial
// backward. A NaN or -inf coordinate behaves exactly as 0 (the lower bound) and +inf as 1: the
// same features and table gradient, bit for bit, as those clamped positions through the same
// path, a zero Jacobian along that axis, and every output finite (before, the scalar paths cast
// the NaN to int: undefined behaviour, an out-of-bounds read in forward and write in backward).
template <class T>
void check_non_finite_positions(int features_per_level) {
  HashGridConfig c = small_config();
  c.features_per_level = features_per_level;
  HashGrid<T> g(c);
  Rng rng(23);
  std::vector<T> table(g.num_params());
  g.init_params(table.data(), rng);
  const int n = 37, K = g.feature_dim();  // two blocks of 16 and a tail of 5
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  std::vector<T> p[3], clamped[3];
  for (int a = 0; a < 3; ++a) {
    p[a].resize(n);
    for (int i = 0; i < n; ++i) p[a][i] = static_cast<T>(rng.uniform());
    clamped[a] = p[a];
  }
  // (sample, axis, value): in the first vector block, the second, and the scalar tail; one
  // sample with every axis non-finite.
  struct Bad {
    int i, axis;
    T value;
  };
  const Bad bad[] = {{0, 0, nan},  {3, 1, inf},  {5, 2, -inf}, {15, 0, -inf}, {17, 1, nan}, {20, 2, inf},
                     {31, 0, inf}, {33, 0, nan}, {33, 1, inf}, {33, 2, -inf}, {36, 2, nan}};
  std::vector<std::vector<bool>> non_finite(3, std::vector<bool>(n, false));
  for (const Bad& b : bad) {
    p[b.axis][b.i] = b.value;
    clamped[b.axis][b.i] = b.value == inf ? T(1) : T(0);
    non_finite[b.axis][b.i] = true;
  }
  // Forward with the Jacobian.
  std::vector<T> f(K * n), j(3 * K * n), fc(K * n), jc(3 * K * n);
  g.forward(table.data(), p[0].data(), p[1].data(), p[2].data(), n, f.data(), n, j.data());
  g.forward(table.data(), clamped[0].data(), clamped[1].data(), clamped[2].data(), n, fc.data(), n, jc.data());
  for (int k = 0; k < K; ++k)
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE(std::isfinite(f[k * n + i])) << "feature " << k << " sample " << i;
      ASSERT_EQ(f[k * n + i], fc[k * n + i]) << "feature " << k << " sample " << i;
      for (int a = 0; a < 3; ++a) {
        const T v = j[(a * K + k) * n + i];
        ASSERT_TRUE(std::isfinite(v));
        const T want = non_finite[a][i] ? T(0) : jc[(a * K + k) * n + i];
        ASSERT_EQ(v, want) << "axis " << a << " sample " << i;
      }
    }
  // Features without the Jacobian take the same values.
  std::vector<T> f2(K * n);
  g.forward(table.data(), p[0].data(), p[1].data(), p[2].data(), n, f2.data(), n);
  EXPECT_EQ(f2, f);
  // Tiled forward (tiles of 16: the non-finite samples fall in vector blocks and in tails).
  std::vector<T> ft(K * n), jt(3 * K * n);
  g.forward_tiled(table.data(), p[0].data(), p[1].data(), p[2].data(), n, 16, ft.data(), jt.data());
  for (T v : ft) ASSERT_TRUE(std::isfinite(v));
  for (T v : jt) ASSERT_TRUE(std::isfinite(v));
  // Backward: the gradient and the touched rows of the clamped positions, all finite.
  std::vector<T> d(K * n);
  for (T& v : d) v = static_cast<T>(rng.normal());
  std::vector<T> grad(g.num_params(), T(0)), grad_c(g.num_params(), T(0));
  TouchedRows t = g.make_touched(), tc = g.make_touched();
  g.backward(p[0].data(), p[1].data(), p[2].data(), n, d.data(), n, 0, c.levels, grad.data(), &t);
  g.backward(clamped[0].data(), clamped[1].data(), clamped[2].data(), n, d.data(), n, 0, c.levels, grad_c.data(),
             &tc);
  for (size_t k = 0; k < grad.size(); ++k) {
    ASSERT_TRUE(std::isfinite(grad[k])) << k;
    ASSERT_EQ(grad[k], grad_c[k]) << k;
  }
  EXPECT_EQ(t.bits, tc.bits);
  EXPECT_GT(t.count(), 0);
  // Spatial backward from the Jacobian.
  std::vector<T> dx(n), dy(n), dz(n);
  g.spatial_backward(j.data(), d.data(), n, n, dx.data(), dy.data(), dz.data(), false);
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(std::isfinite(dx[i]) && std::isfinite(dy[i]) && std::isfinite(dz[i])) << i;
    if (non_finite[0][i]) {
      EXPECT_EQ(dx[i], T(0)) << i;
    }
  }
}

TEST(HashGrid, NonFinitePositionsClampToTheBoxInEveryPath) {
  for (int F : {1, 2, 4}) {
    SCOPED_TRACE("F = " + std::to_string(F));
    check_non_finite_positions<double>(F);
    check_non_finite_positions<float>(F);  // F = 2: the AVX-512 kernels when compiled
  }
}

}  // namespace
}  // namespace unislam::field
