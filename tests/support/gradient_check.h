// Central finite differences against an analytic gradient or Jacobian, in the spirit of Ceres'
// GradientChecker: every checked entry k gets the numeric partial (f(x + h e_k) - f(x - h e_k)) / 2h,
// and the result reports the largest absolute and relative errors and the worst entry, so a
// failure names the entry, both values and its tolerance. Entry k passes when
//   |analytic_k - numeric_k| <= abs_tol + rel_tol * |numeric_k|
// (ASSERT_NEAR(analytic, numeric, tol * (1 + |numeric|)) is abs_tol = rel_tol = tol).
//
//   GradientCheckOptions o;
//   o.step = 1e-6;
//   o.abs_tol = o.rel_tol = 1e-6;
//   EXPECT_TRUE(GradientMatches(check_gradient(loss, x, analytic, o)));
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace unislam::test {

struct GradientCheckOptions {
  double step = 1e-6;          // h; with relative_step, h_k = step * max(1, |x_k|)
  bool relative_step = false;  // needs the values x_k (check_gradient has them; check_partials takes x)
  double abs_tol = 0;
  double rel_tol = 0;
  std::vector<int64_t> indices;  // the entries to check; empty: 0, stride, 2 stride, ... < n
  int64_t stride = 1;
};

struct GradientCheckResult {
  int64_t checked = 0;         // entries compared
  int64_t failures = 0;        // entries outside their tolerance
  double max_abs_error = 0;    // max_k |analytic_k - numeric_k|
  double max_rel_error = 0;    // max_k |analytic_k - numeric_k| / max(|analytic_k|, |numeric_k|)
  // The entry furthest outside (or, when all pass, closest to) its tolerance.
  int64_t worst_index = -1;    // the entry (for a Jacobian: output * inputs + input)
  int64_t worst_output = -1;   // for a Jacobian: the output row of worst_index, else -1
  double worst_analytic = 0, worst_numeric = 0, worst_tolerance = 0;
  double worst_ratio = 0;      // |error| / tolerance at the worst entry (<= 1 passes)
  bool ok() const { return checked > 0 && failures == 0; }

  // Adds one comparison (the checkers call this; tests with their own numeric values may too).
  void add(int64_t index, double analytic, double numeric, double abs_tol, double rel_tol, int64_t output = -1) {
    const double err = std::abs(analytic - numeric);
    const double tol = abs_tol + rel_tol * std::abs(numeric);
    const double scale = std::max(std::abs(analytic), std::abs(numeric));
    ++checked;
    const bool pass = err <= tol;  // as ASSERT_NEAR: NaN never passes
    failures += pass ? 0 : 1;
    max_abs_error = std::max(max_abs_error, err);
    if (scale > 0) max_rel_error = std::max(max_rel_error, err / scale);
    const double ratio = !pass ? (tol > 0 && std::isfinite(err) ? err / tol : std::numeric_limits<double>::infinity())
                               : (tol > 0 ? err / tol : 0.0);
    if (worst_index < 0 || ratio > worst_ratio) {
      worst_index = index;
      worst_output = output;
      worst_analytic = analytic;
      worst_numeric = numeric;
      worst_tolerance = tol;
      worst_ratio = ratio;
    }
  }
};

// The entries a check visits: options.indices, or every stride-th entry of n.
inline std::vector<int64_t> checked_indices(int64_t n, const GradientCheckOptions& o) {
  if (!o.indices.empty()) return o.indices;
  std::vector<int64_t> idx;
  for (int64_t k = 0; k < n; k += std::max<int64_t>(1, o.stride)) idx.push_back(k);
  return idx;
}

inline double fd_step(const GradientCheckOptions& o, const double* x, int64_t k) {
  return o.relative_step && x ? o.step * std::max(1.0, std::abs(x[k])) : o.step;
}

// The general form, for parameters that are not one vector: value_at(k, delta) is the function
// with entry k moved by delta (and every other entry where it is), analytic(k) its analytic
// partial. `x` (optional) holds the entries' values, for relative steps.
template <class ValueAt, class Analytic>
GradientCheckResult check_partials(int64_t n, ValueAt&& value_at, Analytic&& analytic, const GradientCheckOptions& o,
                                   const double* x = nullptr) {
  GradientCheckResult r;
  for (int64_t k : checked_indices(n, o)) {
    const double h = fd_step(o, x, k);
    const double numeric = (value_at(k, h) - value_at(k, -h)) / (2 * h);
    r.add(k, analytic(k), numeric, o.abs_tol, o.rel_tol);
  }
  return r;
}

// f(x) -> double against analytic[k] = df/dx_k.
template <class F>
GradientCheckResult check_gradient(F&& f, std::vector<double> x, const std::vector<double>& analytic,
                                   const GradientCheckOptions& o) {
  const std::vector<double> x0 = x;
  auto value_at = [&](int64_t k, double delta) {
    x[k] = x0[k] + delta;
    const double v = f(static_cast<const std::vector<double>&>(x));
    x[k] = x0[k];
    return v;
  };
  return check_partials(
      static_cast<int64_t>(x.size()), value_at, [&](int64_t k) { return analytic[k]; }, o, x0.data());
}

// f(x) -> std::vector<double> (m outputs) against analytic(i, k) = df_i/dx_k; every output of
// each checked input. worst_index is i * x.size() + k, worst_output i.
template <class F, class Jacobian>
GradientCheckResult check_jacobian(F&& f, std::vector<double> x, Jacobian&& analytic, const GradientCheckOptions& o) {
  const std::vector<double> x0 = x;
  const int64_t n = static_cast<int64_t>(x.size());
  GradientCheckResult r;
  for (int64_t k : checked_indices(n, o)) {
    const double h = fd_step(o, x0.data(), k);
    x[k] = x0[k] + h;
    const std::vector<double> fp = f(static_cast<const std::vector<double>&>(x));
    x[k] = x0[k] - h;
    const std::vector<double> fm = f(static_cast<const std::vector<double>&>(x));
    x[k] = x0[k];
    for (size_t i = 0; i < fp.size(); ++i)
      r.add(static_cast<int64_t>(i) * n + k, analytic(static_cast<int64_t>(i), k), (fp[i] - fm[i]) / (2 * h),
            o.abs_tol, o.rel_tol, static_cast<int64_t>(i));
  }
  return r;
}

// EXPECT_TRUE(GradientMatches(result)) << "what"; the failure names the worst entry.
inline ::testing::AssertionResult GradientMatches(const GradientCheckResult& r) {
  if (r.ok()) return ::testing::AssertionSuccess();
  auto f = ::testing::AssertionFailure();
  if (r.checked == 0) return f << "no entry was checked";
  f << r.failures << " of " << r.checked << " entries outside tolerance; worst entry " << r.worst_index;
  if (r.worst_output >= 0) f << " (output " << r.worst_output << ")";
  f << ": analytic " << r.worst_analytic << ", numeric " << r.worst_numeric << ", |error| "
    << std::abs(r.worst_analytic - r.worst_numeric) << " > tolerance " << r.worst_tolerance << "; max abs error "
    << r.max_abs_error << ", max rel error " << r.max_rel_error;
  return f;
}

}  // namespace unislam::test
