// Compositing and predictive uncertainty: identities of the weights (p = 1 - exp(-sum sigma)),
// and central finite differences (double) of colour, depth, p, beta_m and depth std w.r.t. the
// SDF values, beta and the sample colours.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "slam/render/composite.h"
#include "tests/support/gradient_check.h"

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
  test::GradientCheckOptions fd;
  fd.step = 1e-6;
  fd.abs_tol = fd.rel_tol = 1e-7;
  const test::GradientCheckResult cs =
      test::check_gradient([&](const std::vector<double>& ss) { return loss(ss, beta, rgb); }, s, d_s, fd);
  EXPECT_TRUE(test::GradientMatches(cs)) << "s " << cs.worst_index;
  EXPECT_EQ(cs.checked, n);
  const test::GradientCheckResult cb = test::check_gradient(
      [&](const std::vector<double>& b) { return loss(s, b[0], rgb); }, {beta}, {d_beta}, fd);
  EXPECT_TRUE(test::GradientMatches(cb)) << "beta";
  const test::GradientCheckResult cc =
      test::check_gradient([&](const std::vector<double>& cc2) { return loss(s, beta, cc2); }, rgb, d_rgb, fd);
  EXPECT_TRUE(test::GradientMatches(cc)) << "rgb " << cc.worst_index;
  EXPECT_EQ(cc.checked, 3 * n);
}


// Colour completion (skipped samples take the mean colour of the evaluated ones): the completed
// colour equals p A / W computed here, the full composite when every sample is evaluated, and
// its backward (composite_outputs_backward with a scaled colour gradient plus the completion
// terms) matches central finite differences w.r.t. every weight and evaluated colour.
TEST(Composite, ColorCompletionMatchesDefinitionAndFiniteDifferences) {
  Rng rng(4);
  const int n = 30;
  std::vector<double> w(n), t(n), rgb(3 * n);
  std::vector<uint8_t> ev(n);
  for (int i = 0; i < n; ++i) {
    w[i] = rng.uniform(0.0, 0.05);
    t[i] = 0.1 * (i + 1);
    ev[i] = rng.uniform() < 0.4 ? 1 : 0;
    for (int c = 0; c < 3; ++c) rgb[c * n + i] = ev[i] ? rng.uniform() : 0.0;  // skipped hold 0
  }
  const double gc[3] = {0.7, -1.3, 0.4};
  auto colour = [&](const std::vector<double>& ww, const std::vector<double>& cc) {
    RayOutputs<double> o = composite_outputs(ww.data(), t.data(), cc.data(), n, n);
    complete_color(ww.data(), ev.data(), n, &o);
    return o;
  };
  // Definition.
  double A[3] = {0, 0, 0}, W = 0, P = 0;
  for (int i = 0; i < n; ++i) {
    P += w[i];
    if (!ev[i]) continue;
    W += w[i];
    for (int c = 0; c < 3; ++c) A[c] += w[i] * rgb[c * n + i];
  }
  const RayOutputs<double> out = colour(w, rgb);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.rgb[c], P * A[c] / W, 1e-14);
  // Every sample evaluated: the plain composite.
  {
    std::vector<uint8_t> all(n, 1);
    std::vector<double> full = rgb;
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) full[c * n + i] = 0.3 + 0.02 * i + 0.1 * c;
    RayOutputs<double> o = composite_outputs(w.data(), t.data(), full.data(), n, n);
    const RayOutputs<double> plain = o;
    const ColorCompletion<double> cc = complete_color(w.data(), all.data(), n, &o);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(o.rgb[c], plain.rgb[c], 1e-15);
    EXPECT_NEAR(cc.scale, 1.0, 1e-15);
  }
  // Backward of L = gc . C.
  RayOutputs<double> base = composite_outputs(w.data(), t.data(), rgb.data(), n, n);
  const ColorCompletion<double> cc = complete_color(w.data(), ev.data(), n, &base);
  RayOutputs<double> g;
  for (int c = 0; c < 3; ++c) g.rgb[c] = cc.scale * gc[c];
  std::vector<double> d_w(n), d_rgb(3 * n, 0.0);
  composite_outputs_backward(w.data(), t.data(), rgb.data(), n, n, base, g, d_w.data(), d_rgb.data());
  complete_color_backward(cc, ev.data(), n, gc, d_w.data());
  auto loss = [&](const std::vector<double>& ww, const std::vector<double>& cc2) {
    const RayOutputs<double> o = colour(ww, cc2);
    return gc[0] * o.rgb[0] + gc[1] * o.rgb[1] + gc[2] * o.rgb[2];
  };
  test::GradientCheckOptions fd;  // every weight (evaluated and skipped samples)
  fd.step = 1e-7;
  fd.abs_tol = fd.rel_tol = 1e-6;
  const test::GradientCheckResult cw =
      test::check_gradient([&](const std::vector<double>& ww) { return loss(ww, rgb); }, w, d_w, fd);
  EXPECT_TRUE(test::GradientMatches(cw)) << "w " << cw.worst_index << (ev[cw.worst_index] ? " evaluated" : " skipped");
  EXPECT_EQ(cw.checked, n);
  for (int i = 0; i < n; ++i)  // the colours of the evaluated samples
    if (ev[i])
      for (int c = 0; c < 3; ++c) fd.indices.push_back(c * n + i);
  const test::GradientCheckResult crgb =
      test::check_gradient([&](const std::vector<double>& cc2) { return loss(w, cc2); }, rgb, d_rgb, fd);
  EXPECT_TRUE(test::GradientMatches(crgb)) << "rgb " << crgb.worst_index / n << " " << crgb.worst_index % n;
  EXPECT_GT(crgb.checked, 0);
}

}  // namespace
}  // namespace unislam::render
