// Compositing and predictive uncertainty: identities of the weights (p = 1 - exp(-sum sigma)),
// and central finite differences (double) of colour, depth, p, beta_m and depth std w.r.t. the
// SDF values, beta and the sample colours.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "slam/render/composite.h"

namespace unislam::render {
namespace {

TEST(Composite, WeightsMatchDefinition) {
  Rng rng(1);
  const int n = 42;
  std::vector<double> s(n), w(n);
  for (auto& v : s) v = rng.uniform(-1, 1);
  const double beta = 10;
  const double p = composite_weights(s.data(), n, beta, w.data());
  double sum_sigma = 0, sum_w = 0;
  for (int i = 0; i < n; ++i) {
    const double sigma_i = beta / (1 + std::exp(beta * s[i]));  // beta Sigmoid(-beta s)
    double Ti = 1;
    for (int j = 0; j < i; ++j) Ti *= std::exp(-beta / (1 + std::exp(beta * s[j])));
    EXPECT_NEAR(w[i], Ti * (1 - std::exp(-sigma_i)), 1e-12);
    sum_sigma += sigma_i;
    sum_w += w[i];
  }
  EXPECT_NEAR(p, 1 - std::exp(-sum_sigma), 1e-12);  // paper eq. 5
  EXPECT_NEAR(p, sum_w, 1e-12);
  // Far from any surface (s = 1 everywhere, 5 samples) the ray is uncertain: beta_m near 1.
  std::vector<double> free_s(5, 1.0), fw(5);
  const double pf = composite_weights(free_s.data(), 5, beta, fw.data());
  const RayOutputs<double> o = composite_outputs<double>(fw.data(), free_s.data(), nullptr, 0, 5);
  EXPECT_LT(pf, 0.01);
  EXPECT_GT(o.beta_m, 0.98);
}

TEST(Composite, OutputsAndUncertaintyMatchFiniteDifferences) {
  Rng rng(2);
  const int n = 8;
  std::vector<double> s(n), t(n), rgb(3 * n);
  for (int i = 0; i < n; ++i) {
    s[i] = 2.0 - 2.2 * i / (n - 1) + 0.1 * rng.normal();  // reaches the surface
    t[i] = 0.5 + 0.05 * i;
  }
  for (auto& v : rgb) v = rng.uniform();
  const double beta = 1.5;  // soft enough that p < 1 (uncertainty gradient non-zero)
  RayOutputs<double> coef;
  for (int c = 0; c < 3; ++c) coef.rgb[c] = rng.normal();
  coef.depth = rng.normal();
  coef.p = rng.normal();
  coef.beta_m = rng.normal();
  coef.depth_std = rng.normal();
  auto loss = [&](const std::vector<double>& ss, double b, const std::vector<double>& cc) {
    std::vector<double> w(n);
    composite_weights(ss.data(), n, b, w.data());
    const RayOutputs<double> o = composite_outputs(w.data(), t.data(), cc.data(), n, n);
    double L = coef.depth * o.depth + coef.p * o.p + coef.beta_m * o.beta_m + coef.depth_std * o.depth_std;
    for (int c = 0; c < 3; ++c) L += coef.rgb[c] * o.rgb[c];
    return L;
  };
  std::vector<double> w(n), d_w(n), d_rgb(3 * n), d_s(n);
  composite_weights(s.data(), n, beta, w.data());
  const RayOutputs<double> out = composite_outputs(w.data(), t.data(), rgb.data(), n, n);
  EXPECT_GT(out.beta_m, 1e-4);
  composite_outputs_backward(w.data(), t.data(), rgb.data(), n, n, out, coef, d_w.data(), d_rgb.data());
  double d_beta = 0;
  composite_weights_backward(s.data(), w.data(), n, beta, d_w.data(), d_s.data(), &d_beta);
  const double h = 1e-6;
  for (int i = 0; i < n; ++i) {
    std::vector<double> sp = s, sm = s;
    sp[i] += h;
    sm[i] -= h;
    const double fd = (loss(sp, beta, rgb) - loss(sm, beta, rgb)) / (2 * h);
    EXPECT_NEAR(d_s[i], fd, 1e-7 * (1 + std::abs(fd))) << "s " << i;
  }
  const double fdb = (loss(s, beta + h, rgb) - loss(s, beta - h, rgb)) / (2 * h);
  EXPECT_NEAR(d_beta, fdb, 1e-7 * (1 + std::abs(fdb)));
  for (int k = 0; k < 3 * n; ++k) {
    std::vector<double> cp = rgb, cm = rgb;
    cp[k] += h;
    cm[k] -= h;
    const double fd = (loss(s, beta, cp) - loss(s, beta, cm)) / (2 * h);
    EXPECT_NEAR(d_rgb[k], fd, 1e-7 * (1 + std::abs(fd))) << "rgb " << k;
  }
}

}  // namespace
}  // namespace unislam::render
