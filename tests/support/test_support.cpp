// The shared test helpers themselves: the gradient checker passes an exact gradient, fails a
// wrong one and names the entry, and honours its tolerances and index selection; the JSON
// assertions compare by value at a pointer; TempDir folders are distinct and removed; the tool
// runner captures exit status, stdout and stderr.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tests/support/gradient_check.h"
#include "tests/support/json_assert.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam::test {
namespace {

// f(x) = sum_k (k + 1) x_k^3, gradient 3 (k + 1) x_k^2.
double cubic(const std::vector<double>& x) {
  double s = 0;
  for (size_t k = 0; k < x.size(); ++k) s += (k + 1) * x[k] * x[k] * x[k];
  return s;
}
std::vector<double> cubic_gradient(const std::vector<double>& x) {
  std::vector<double> g(x.size());
  for (size_t k = 0; k < x.size(); ++k) g[k] = 3 * (k + 1) * x[k] * x[k];
  return g;
}

TEST(GradientCheck, ExactGradientPassesAndAWrongEntryIsNamed) {
  const std::vector<double> x = {0.3, -1.2, 2.0, 0.7, -0.4};
  GradientCheckOptions o;
  o.step = 1e-5;
  o.abs_tol = o.rel_tol = 1e-8;  // central differences of a cubic: error h^2 (k + 1) ~ 5e-10
  const GradientCheckResult good = check_gradient(cubic, x, cubic_gradient(x), o);
  EXPECT_TRUE(GradientMatches(good));
  EXPECT_EQ(good.checked, 5);
  EXPECT_EQ(good.failures, 0);
  EXPECT_LT(good.max_abs_error, 1e-8);

  std::vector<double> wrong = cubic_gradient(x);
  wrong[3] *= 1.001;
  const GradientCheckResult bad = check_gradient(cubic, x, wrong, o);
  EXPECT_FALSE(GradientMatches(bad));
  EXPECT_EQ(bad.failures, 1);
  EXPECT_EQ(bad.worst_index, 3);
  EXPECT_NEAR(bad.worst_analytic, wrong[3], 0.0);
  EXPECT_NEAR(bad.worst_numeric, cubic_gradient(x)[3], 1e-8);
  EXPECT_NEAR(bad.max_rel_error, 1e-3 / 1.001, 1e-6);
  EXPECT_GT(bad.worst_ratio, 1.0);
  EXPECT_TRUE(Contains(GradientMatches(bad).message(), "worst entry 3"));
}

TEST(GradientCheck, ToleranceIsAbsolutePlusRelativeOfTheNumericValue) {
  // d/dx (x^2) at 10 is 20; an analytic value off by 0.01 passes exactly when
  // 0.01 <= abs + rel * 20.
  auto square = [](const std::vector<double>& x) { return x[0] * x[0]; };
  GradientCheckOptions o;
  o.step = 1e-3;  // exact for a quadratic up to rounding
  o.abs_tol = 0.0;
  o.rel_tol = 6e-4;  // 0.012
  EXPECT_TRUE(GradientMatches(check_gradient(square, {10.0}, {20.01}, o)));
  o.rel_tol = 4e-4;  // 0.008
  EXPECT_FALSE(GradientMatches(check_gradient(square, {10.0}, {20.01}, o)));
  o.abs_tol = 0.005;  // 0.013
  EXPECT_TRUE(GradientMatches(check_gradient(square, {10.0}, {20.01}, o)));
  // A NaN gradient never passes; nothing checked is no pass either.
  EXPECT_FALSE(GradientMatches(check_gradient(square, {10.0}, {std::nan("")}, o)));
  EXPECT_FALSE(GradientMatches(GradientCheckResult{}));
}

TEST(GradientCheck, IndicesStrideRelativeStepsAndJacobians) {
  std::vector<double> x(10);
  for (int k = 0; k < 10; ++k) x[k] = 0.1 * k - 0.3;
  std::vector<double> g = cubic_gradient(x);
  g[4] = 1e3;  // wrong, but never visited below
  GradientCheckOptions o;
  o.step = 1e-6;
  o.abs_tol = o.rel_tol = 1e-6;
  o.stride = 3;  // 0, 3, 6, 9
  GradientCheckResult r = check_gradient(cubic, x, g, o);
  EXPECT_TRUE(GradientMatches(r));
  EXPECT_EQ(r.checked, 4);
  o.stride = 1;
  o.indices = {1, 2, 8};
  r = check_gradient(cubic, x, g, o);
  EXPECT_TRUE(GradientMatches(r));
  EXPECT_EQ(r.checked, 3);
  o.indices = {4};
  EXPECT_FALSE(GradientMatches(check_gradient(cubic, x, g, o)));

  // Relative steps: h = step * max(1, |x|); a step of 1e-6 at x = 1e6 would be lost to rounding.
  GradientCheckOptions rel;
  rel.step = 1e-6;
  rel.relative_step = true;
  rel.rel_tol = 1e-6;
  auto lin = [](const std::vector<double>& v) { return 3 * v[0]; };
  EXPECT_TRUE(GradientMatches(check_gradient(lin, {1e6}, {3.0}, rel)));

  // check_partials with its own perturbation, and a Jacobian: (x0 x1, x0 + 2 x1).
  GradientCheckOptions po;
  po.abs_tol = po.rel_tol = 1e-6;
  const GradientCheckResult p = check_partials(
      2,
      [&](int64_t k, double d) {
        std::vector<double> y = x;
        y[k] += d;
        return cubic(y);
      },
      [&](int64_t k) { return cubic_gradient(x)[k]; }, po);
  EXPECT_TRUE(GradientMatches(p));
  EXPECT_EQ(p.checked, 2);
  auto f = [](const std::vector<double>& v) { return std::vector<double>{v[0] * v[1], v[0] + 2 * v[1]}; };
  const std::vector<double> at = {1.5, -2.0};
  auto jac = [&](int64_t i, int64_t k) { return i == 0 ? (k == 0 ? at[1] : at[0]) : (k == 0 ? 1.0 : 2.0); };
  GradientCheckOptions jo;
  jo.abs_tol = 1e-8;
  GradientCheckResult j = check_jacobian(f, at, jac, jo);
  EXPECT_TRUE(GradientMatches(j));
  EXPECT_EQ(j.checked, 4);
  auto wrong_jac = [&](int64_t i, int64_t k) { return i == 1 && k == 1 ? 2.5 : jac(i, k); };
  j = check_jacobian(f, at, wrong_jac, jo);
  EXPECT_FALSE(GradientMatches(j));
  EXPECT_EQ(j.worst_output, 1);
  EXPECT_EQ(j.worst_index, 1 * 2 + 1);
}

TEST(JsonAssert, ValuesAtPointers) {
  nlohmann::json j;
  ASSERT_TRUE(ParseJson(R"({"totals": {"failed": 1, "fps": 2.5}, "frames": [{"error": "bad depth.png"}, {}]})", &j));
  EXPECT_TRUE(JsonEq(j, "/totals/failed", 1));
  EXPECT_TRUE(JsonEq(j, "/totals/failed", 1.0));  // JSON numbers compare by value
  EXPECT_FALSE(JsonEq(j, "/totals/failed", "1"));  // but a string is not a number
  EXPECT_FALSE(JsonEq(j, "/failed", 1));           // the right key in the wrong object
  EXPECT_TRUE(JsonHas(j, "/frames/1"));
  EXPECT_FALSE(JsonHas(j, "/frames/2"));
  EXPECT_FALSE(JsonHas(j, "/frames/1/error"));
  EXPECT_TRUE(JsonStringContains(j, "/frames/0/error", "depth.png"));
  EXPECT_FALSE(JsonStringContains(j, "/frames/0/error", "colour"));
  EXPECT_FALSE(JsonStringContains(j, "/totals/fps", "2.5"));  // not a string
  EXPECT_TRUE(Contains(JsonEq(j, "/totals/fps", 3).message(), "/totals/fps is 2.5, want 3"));
  nlohmann::json bad;
  EXPECT_FALSE(ParseJson("{\"truncated\": ", &bad));
  EXPECT_FALSE(ReadJsonFile("/nonexistent/unislam/file.json", &bad));
}

TEST(TempDir, DistinctFoldersRemovedAfterwards) {
  std::string a_path, b_path;
  {
    const TempDir a, b("leaf");
    a_path = a.path();
    b_path = b.path();
    EXPECT_NE(a_path, b_path);
    EXPECT_TRUE(std::filesystem::is_directory(a_path));
    EXPECT_TRUE(std::filesystem::is_directory(b_path));
    EXPECT_EQ(std::filesystem::path(b_path).filename(), "leaf");
    EXPECT_TRUE(Contains(a_path, "TempDir_DistinctFoldersRemovedAfterwards"));
    std::ofstream(a.file("x.txt")) << "x";
    EXPECT_TRUE(std::filesystem::exists(a_path + "/x.txt"));
  }
  EXPECT_FALSE(std::filesystem::exists(a_path));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(b_path).parent_path()));  // leaf's parent too
}

TEST(RunTool, CapturesExitStatusStdoutAndStderr) {
  const ToolRun r = run_command("/bin/sh", "-c 'echo out; echo err >&2; exit 3'");
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.err, "err\n");
  EXPECT_EQ(run_command("/bin/sh", "-c true").rc, 0);
}

}  // namespace
}  // namespace unislam::test
