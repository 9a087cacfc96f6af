// Pose parametrisation: rays_from_pose against the rotation matrix of the SE(3) pose, the
// quaternion rotation's derivatives and pose_backward against central finite differences of a
// loss of the rays written here (linear in the origins, quadratic in the directions).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "core/rng.h"
#include "slam/tracking/pose.h"
#include "tests/support/gradient_check.h"

namespace unislam {
namespace {

struct Dirs {
  std::vector<double> x, y, z;
};

Dirs random_dirs(int n, Rng& rng) {
  Dirs d;
  for (int i = 0; i < n; ++i) {
    d.x.push_back(rng.uniform(-0.6, 0.6));
    d.y.push_back(rng.uniform(-0.5, 0.5));
    d.z.push_back(1.0);
  }
  return d;
}

PoseParams test_pose() {
  PoseParams p;
  p.q = {0.9, 0.2, -0.3, 0.15};  // not unit: the forward normalises
  p.t = {0.4, -0.2, 1.1};
  return p;
}

// L = sum_i a_i . o_i + b_i . d_i + c_i |d_i|^2 with fixed random coefficients.
struct Loss {
  std::vector<std::array<double, 3>> a, b;
  std::vector<double> c;
  double value(const render::RayBatch<double>& r) const {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      const double o[3] = {r.ox[i], r.oy[i], r.oz[i]}, d[3] = {r.dx[i], r.dy[i], r.dz[i]};
      for (int k = 0; k < 3; ++k) s += a[i][k] * o[k] + b[i][k] * d[k] + c[i] * d[k] * d[k];
    }
    return s;
  }
  render::RayGrads<double> grads(const render::RayBatch<double>& r) const {
    render::RayGrads<double> g;
    g.resize(static_cast<int64_t>(a.size()));
    for (size_t i = 0; i < a.size(); ++i) {
      g.d_ox[i] = a[i][0], g.d_oy[i] = a[i][1], g.d_oz[i] = a[i][2];
      g.d_dx[i] = b[i][0] + 2 * c[i] * r.dx[i];
      g.d_dy[i] = b[i][1] + 2 * c[i] * r.dy[i];
      g.d_dz[i] = b[i][2] + 2 * c[i] * r.dz[i];
    }
    return g;
  }
};

render::RayBatch<double> rays_at(const PoseParams& p, const Dirs& d) {
  render::RayBatch<double> r;
  const int64_t n = static_cast<int64_t>(d.x.size());
  r.resize(n);
  rays_from_pose(p, d.x.data(), d.y.data(), d.z.data(), n, &r);
  return r;
}

TEST(Pose, RaysFollowTheSe3Pose) {
  Rng rng(1);
  const Dirs d = random_dirs(20, rng);
  const PoseParams p = test_pose();
  const SE3d T = p.to_se3();
  const render::RayBatch<double> r = rays_at(p, d);
  for (size_t i = 0; i < d.x.size(); ++i) {
    const Vec3d dw = T.linear() * Vec3d(d.x[i], d.y[i], d.z[i]);
    EXPECT_NEAR(r.dx[i], dw.x(), 1e-12);
    EXPECT_NEAR(r.dy[i], dw.y(), 1e-12);
    EXPECT_NEAR(r.dz[i], dw.z(), 1e-12);
    EXPECT_EQ(r.ox[i], p.t[0]);
  }
  // Round trip through SE(3) keeps the rotation (the quaternion comes back normalised).
  const PoseParams back = PoseParams::from_se3(T);
  EXPECT_TRUE(back.to_se3().isApprox(T, 1e-12));
}

TEST(Pose, RotationDerivativesMatchFiniteDifferences) {
  const double q[4] = {0.7, -0.3, 0.5, 0.4};
  double R[3][3], dR[4][3][3];
  quat_rotation(q, R, dR);
  // Output 3 a + b: R[a][b].
  auto rotation = [](const std::vector<double>& qq) {
    double Rq[3][3];
    quat_rotation(qq.data(), Rq, nullptr);
    std::vector<double> out;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) out.push_back(Rq[a][b]);
    return out;
  };
  test::GradientCheckOptions fd;
  fd.step = 1e-6;
  fd.abs_tol = 1e-8;
  const test::GradientCheckResult check = test::check_jacobian(
      rotation, {q[0], q[1], q[2], q[3]}, [&](int64_t i, int64_t k) { return dR[k][i / 3][i % 3]; }, fd);
  EXPECT_TRUE(test::GradientMatches(check)) << "R[" << check.worst_output / 3 << "][" << check.worst_output % 3
                                            << "] / q" << check.worst_index % 4;
  EXPECT_EQ(check.checked, 36);
}

TEST(Pose, BackwardMatchesFiniteDifferences) {
  Rng rng(2);
  const int n = 30;
  const Dirs d = random_dirs(n, rng);
  Loss L;
  for (int i = 0; i < n; ++i) {
    L.a.push_back({rng.normal(), rng.normal(), rng.normal()});
    L.b.push_back({rng.normal(), rng.normal(), rng.normal()});
    L.c.push_back(rng.normal());
  }
  const PoseParams p = test_pose();
  const render::RayBatch<double> r = rays_at(p, d);
  const render::RayGrads<double> g = L.grads(r);
  // A sub-range [begin, end) as the mapper uses it: directions start at ray begin.
  const int begin = 5, end = 25;
  std::array<double, 4> dq;
  std::array<double, 3> dt;
  pose_backward(p, d.x.data() + begin, d.y.data() + begin, d.z.data() + begin, g, begin, end, &dq, &dt);
  Dirs sub;
  Loss Ls;
  for (int i = begin; i < end; ++i) {
    sub.x.push_back(d.x[i]), sub.y.push_back(d.y[i]), sub.z.push_back(d.z[i]);
    Ls.a.push_back(L.a[i]), Ls.b.push_back(L.b[i]), Ls.c.push_back(L.c[i]);
  }
  // Entries 0-3: q, 4-6: t.
  test::GradientCheckOptions fd;
  fd.step = 1e-6;
  fd.abs_tol = fd.rel_tol = 1e-6;
  const test::GradientCheckResult check = test::check_partials(
      7,
      [&](int64_t k, double delta) {
        PoseParams pd = p;
        (k < 4 ? pd.q[k] : pd.t[k - 4]) += delta;
        return Ls.value(rays_at(pd, sub));
      },
      [&](int64_t k) { return k < 4 ? dq[k] : dt[k - 4]; }, fd);
  EXPECT_TRUE(test::GradientMatches(check)) << (check.worst_index < 4 ? "q " : "t ") << check.worst_index % 4;
  EXPECT_EQ(check.checked, 7);
  // Scale invariance of the normalised quaternion: d L / d q is orthogonal to q.
  EXPECT_NEAR(dq[0] * p.q[0] + dq[1] * p.q[1] + dq[2] * p.q[2] + dq[3] * p.q[3], 0.0, 1e-9);
}

}  // namespace
}  // namespace unislam
