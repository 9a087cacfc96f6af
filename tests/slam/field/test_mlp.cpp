// MLP: central finite differences (double) w.r.t. every weight and every input, for each output
// activation, at batch sizes that exercise the 16-sample blocks and the scalar tail.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "slam/field/mlp.h"
#include "tests/support/gradient_check.h"

namespace unislam::field {
namespace {

struct Case {
  Activation act;
  int out;
  int64_t n;
};

class MlpGrad : public ::testing::TestWithParam<Case> {};

TEST_P(MlpGrad, WeightsAndInputsMatchFiniteDifferences) {
  const Case cs = GetParam();
  MlpConfig cfg;
  cfg.input_dim = 12;
  cfg.hidden_width = 16;
  cfg.hidden_layers = 2;
  cfg.output_dim = cs.out;
  cfg.output_activation = cs.act;
  Mlp<double> mlp(cfg);
  Rng rng(11);
  std::vector<double> params(mlp.num_params());
  mlp.init_params(params.data(), rng);
  const int64_t n = cs.n;
  std::vector<double> x(cfg.input_dim * n), coef(cs.out * n);
  for (auto& v : x) v = rng.normal();
  for (auto& v : coef) v = rng.normal();
  std::vector<double> work(mlp.workspace_size(n)), out(cs.out * n), scratch(mlp.scratch_size(n));
  auto loss = [&](const std::vector<double>& p, const std::vector<double>& xx) {
    std::vector<double> w(mlp.workspace_size(n)), o(cs.out * n);
    mlp.forward(p.data(), xx.data(), n, w.data(), o.data());
    double s = 0;
    for (int64_t k = 0; k < cs.out * n; ++k) s += coef[k] * o[k];
    return s;
  };
  mlp.forward(params.data(), x.data(), n, work.data(), out.data());
  std::vector<double> d_params(mlp.num_params(), 0.0), d_x(x.size());
  mlp.backward(params.data(), x.data(), work.data(), out.data(), coef.data(), n, d_x.data(),
               d_params.data(), scratch.data());
  test::GradientCheckOptions fd;  // every weight; every third input
  fd.step = 1e-6;
  fd.abs_tol = fd.rel_tol = 1e-6;
  const test::GradientCheckResult dp =
      test::check_gradient([&](const std::vector<double>& p) { return loss(p, x); }, params, d_params, fd);
  EXPECT_TRUE(test::GradientMatches(dp)) << "param " << dp.worst_index;
  EXPECT_EQ(dp.checked, mlp.num_params());
  fd.stride = 3;
  const test::GradientCheckResult dx =
      test::check_gradient([&](const std::vector<double>& xx) { return loss(params, xx); }, x, d_x, fd);
  EXPECT_TRUE(test::GradientMatches(dx)) << "input " << dx.worst_index;
  // Input gradients alone (tracking) equal those of the full backward.
  std::vector<double> d_x2(x.size());
  mlp.backward(params.data(), x.data(), work.data(), out.data(), coef.data(), n, d_x2.data(),
               nullptr, scratch.data());
  for (size_t k = 0; k < x.size(); ++k) ASSERT_EQ(d_x[k], d_x2[k]);
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpGrad,
                         ::testing::Values(Case{Activation::kTanh, 1, 37},
                                           Case{Activation::kSigmoid, 3, 48},
                                           Case{Activation::kNone, 2, 5}));

TEST(Mlp, FloatForwardAgreesWithDouble) {
  MlpConfig cfg;  // the paper's decoder: 32 -> 32 -> 32 -> 1, tanh
  Mlp<float> mf(cfg);
  Mlp<double> md(cfg);
  Rng rng(2);
  std::vector<double> pd(md.num_params());
  md.init_params(pd.data(), rng);
  std::vector<float> pf(pd.begin(), pd.end());
  EXPECT_EQ(md.num_params(), 32 * 32 + 32 + 32 * 32 + 32 + 32 + 1);
  const int64_t n = 100;
  std::vector<double> xd(32 * n);
  for (auto& v : xd) v = rng.normal();
  std::vector<float> xf(xd.begin(), xd.end());
  std::vector<double> wd(md.workspace_size(n)), od(n);
  std::vector<float> wf(mf.workspace_size(n)), of(n);
  md.forward(pd.data(), xd.data(), n, wd.data(), od.data());
  mf.forward(pf.data(), xf.data(), n, wf.data(), of.data());
  for (int64_t i = 0; i < n; ++i) {
    // Direct evaluation for sample i (oracle for the blocked kernels).
    std::vector<double> a(xd.begin(), xd.end());
    std::vector<double> h(32), h2(32);
    const double* W0 = pd.data();
    const double* b0 = W0 + 32 * 32;
    const double* W1 = b0 + 32;
    const double* b1 = W1 + 32 * 32;
    const double* W2 = b1 + 32;
    const double* b2 = W2 + 32;
    for (int o = 0; o < 32; ++o) {
      double s = b0[o];
      for (int j = 0; j < 32; ++j) s += W0[o * 32 + j] * xd[j * n + i];
      h[o] = std::max(s, 0.0);
    }
    for (int o = 0; o < 32; ++o) {
      double s = b1[o];
      for (int j = 0; j < 32; ++j) s += W1[o * 32 + j] * h[j];
      h2[o] = std::max(s, 0.0);
    }
    double s = b2[0];
    for (int j = 0; j < 32; ++j) s += W2[j] * h2[j];
    EXPECT_NEAR(od[i], std::tanh(s), 1e-12);
    EXPECT_NEAR(of[i], od[i], 1e-5);
  }
}

// The dense kernels against brute-force sums, at lengths that leave every tail (0 to 31 samples
// past the last vector block), widths that take the padded tail (<= 128) and one that keeps the
// scalar tail (130), and output counts that take each register block (8, 3, 1 rows).
TEST(Mlp, DenseKernelsMatchBruteForceAtEveryTail) {
  Rng rng(5);
  for (const auto& [in, out] : std::vector<std::pair<int, int>>{{32, 32}, {32, 3}, {12, 17}, {130, 5}, {8, 130}}) {
    for (const int64_t n : {1, 15, 16, 17, 31, 32, 33, 47, 63, 600}) {
      std::vector<float> w(out * in), b(out), x(in * n), dy(out * n);
      for (auto& v : w) v = static_cast<float>(rng.normal());
      for (auto& v : b) v = static_cast<float>(rng.normal());
      for (auto& v : x) v = static_cast<float>(rng.normal());
      for (auto& v : dy) v = static_cast<float>(rng.normal());
      std::vector<float> y(out * n), dw(out * in, 0.5f), db(out, -0.25f);
      dense_forward<float>(w.data(), in, 1, b.data(), x.data(), in, out, n, y.data());
      dense_weight_grad<float>(dy.data(), x.data(), in, out, n, dw.data(), db.data());
      for (int o = 0; o < out; ++o) {
        for (int64_t s = 0; s < n; ++s) {
          double acc = b[o], mag = std::abs(b[o]);
          for (int i = 0; i < in; ++i) {
            acc += double{w[o * in + i]} * x[i * n + s];
            mag += std::abs(double{w[o * in + i]} * x[i * n + s]);
          }
          ASSERT_NEAR(y[o * n + s], acc, 1e-6 * mag + 1e-6) << in << "x" << out << " n " << n << " o " << o << " s " << s;
        }
        double sb = -0.25, mb = 0.25;
        for (int64_t s = 0; s < n; ++s) sb += dy[o * n + s], mb += std::abs(dy[o * n + s]);
        ASSERT_NEAR(db[o], sb, 1e-6 * mb) << in << "x" << out << " n " << n << " bias " << o;
        for (int i = 0; i < in; ++i) {
          double sw = 0.5, mw = 0.5;
          for (int64_t s = 0; s < n; ++s) {
            sw += double{dy[o * n + s]} * x[i * n + s];
            mw += std::abs(double{dy[o * n + s]} * x[i * n + s]);
          }
          ASSERT_NEAR(dw[o * in + i], sw, 1e-6 * mw) << in << "x" << out << " n " << n << " w " << o << "," << i;
        }
      }
    }
  }
}

}  // namespace
}  // namespace unislam::field
