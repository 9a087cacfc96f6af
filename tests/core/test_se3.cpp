// SE(3) helpers: quaternion round trips, inverse, exp/log, constant velocity.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "core/se3.h"

namespace unislam {
namespace {

SE3d random_pose(Rng& rng) {
  Quatd q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return se3_from_quat_trans(q, Vec3d(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)));
}

TEST(Se3, QuaternionRoundTrip) {
  Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const SE3d p = random_pose(rng);
    const Quatd q = quat_of(p);
    EXPECT_GE(q.w(), 0.0);
    const SE3d back = se3_from_quat_trans(q, p.translation());
    EXPECT_LT((back.matrix() - p.matrix()).norm(), 1e-12);
  }
}

TEST(Se3, InverseComposesToIdentity) {
  Rng rng(2);
  for (int i = 0; i < 100; ++i) {
    const SE3d p = random_pose(rng);
    EXPECT_LT((compose(p, inverse(p)).matrix() - Mat4d::Identity()).norm(), 1e-12);
    EXPECT_LT((inverse(p).matrix() - p.inverse().matrix()).norm(), 1e-12);
  }
}

TEST(Se3, ExpLogRoundTrip) {
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    Eigen::Matrix<double, 6, 1> xi;
    for (int k = 0; k < 6; ++k) xi[k] = rng.uniform(-1.5, 1.5);
    const SE3d p = se3_exp(xi);
    EXPECT_LT((se3_log(p) - xi).norm(), 1e-9);
  }
}

TEST(Se3, RotationAngleMatchesAxisAngle) {
  for (double a : {0.0, 1e-7, 0.3, 1.5, 3.0, 3.14159}) {
    const Mat3d r = Eigen::AngleAxisd(a, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
    EXPECT_NEAR(rotation_angle(r), a, 1e-9);
  }
}

TEST(Se3, ConstantVelocityRepeatsTheLastMotion) {
  Rng rng(4);
  const SE3d a = random_pose(rng), delta = random_pose(rng);
  const SE3d b = a * delta;
  const SE3d c = constant_velocity(a, b);
  EXPECT_LT((c.matrix() - (b * delta).matrix()).norm(), 1e-12);
}

// Predicting each pose from the two predictions before it (tracking that corrects nothing) stays
// rigid and follows the constant motion: the k-th prediction is a delta^k.
TEST(Se3, ConstantVelocityChainStaysARotation) {
  Rng rng(7);
  const SE3d a = random_pose(rng);
  const SE3d delta = se3_exp((Eigen::Matrix<double, 6, 1>() << 0.01, -0.02, 0.005, 0.03, 0.02, -0.04).finished());
  SE3d prev2 = a, prev1 = a * delta, want = prev1;
  for (int k = 2; k < 300; ++k) {
    const SE3d next = constant_velocity(prev2, prev1);
    want = want * delta;
    prev2 = prev1;
    prev1 = next;
  }
  const Mat3d r = prev1.linear();
  EXPECT_LT((r.transpose() * r - Mat3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LT(rotation_angle_between(prev1, want), 1e-9);
  EXPECT_LT(translation_between(prev1, want), 1e-8);
}

TEST(Se3, MatrixWithNonFiniteEntriesIsKeptAndFlagged) {
  Mat4d m = Mat4d::Identity();
  m(0, 0) = -std::numeric_limits<double>::infinity();
  const SE3d p = se3_from_matrix(m);
  EXPECT_FALSE(is_finite(p));
}

TEST(Se3, So3ExpLogRoundTripNearZeroAndPi) {
  Rng rng(5);
  for (double angle : {1e-10, 1e-6, 0.5, 2.0, 3.1, 3.14159}) {
    for (int i = 0; i < 20; ++i) {
      const Vec3d axis = Vec3d(rng.normal(), rng.normal(), rng.normal()).normalized();
      const Vec3d phi = angle * axis;
      const Mat3d r = so3_exp(phi);
      EXPECT_LT((r.transpose() * r - Mat3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
      EXPECT_LT((so3_log(r) - phi).norm(), 1e-7 * std::max(1.0, angle)) << angle;
      EXPECT_NEAR(rotation_angle(r), angle, 1e-8);
    }
  }
}

TEST(Se3, ExpOfTwistMatchesAnalyticCases) {
  // Pure translation: exp([rho; 0]) translates by rho. Pure rotation about z by 90 degrees.
  Eigen::Matrix<double, 6, 1> xi;
  xi << 1, 2, 3, 0, 0, 0;
  EXPECT_LT((se3_exp(xi).translation() - Vec3d(1, 2, 3)).norm(), 1e-15);
  xi << 0, 0, 0, 0, 0, M_PI / 2;
  const SE3d r = se3_exp(xi);
  EXPECT_LT((r * Vec3d(1, 0, 0) - Vec3d(0, 1, 0)).norm(), 1e-12);
  // Screw motion: rotating by theta about z while translating rho = (0, 0, h) moves along z by h.
  xi << 0, 0, 0.7, 0, 0, 1.3;
  EXPECT_LT((se3_exp(xi).translation() - Vec3d(0, 0, 0.7)).norm(), 1e-12);
  // Derivative at 0 is the twist's hat (finite differences).
  Eigen::Matrix<double, 6, 1> w;
  w << 0.3, -0.2, 0.5, 0.1, 0.4, -0.3;
  const double h = 1e-6;
  const Mat4d d = (se3_exp(h * w).matrix() - se3_exp(-h * w).matrix()) / (2 * h);
  Mat4d want = Mat4d::Zero();
  want.block<3, 3>(0, 0) << 0, -w[5], w[4], w[5], 0, -w[3], -w[4], w[3], 0;
  want.block<3, 1>(0, 3) = w.head<3>();
  EXPECT_LT((d - want).norm(), 1e-8);
}

TEST(Se3, MatrixIsReorthonormalisedToTheNearestRotation) {
  Rng rng(6);
  for (int i = 0; i < 50; ++i) {
    const SE3d p = random_pose(rng);
    Mat4d m = p.matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) += 1e-7 * rng.normal();  // text round-off
    const SE3d q = se3_from_matrix(m);
    EXPECT_LT((q.linear().transpose() * q.linear() - Mat3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(q.linear().determinant(), 1.0, 1e-12);
    EXPECT_LT((q.matrix() - p.matrix()).norm(), 1e-6);
    EXPECT_EQ(q.translation(), Vec3d(m.block<3, 1>(0, 3)));
  }
}

TEST(Se3, TumOrderAndCanonicalQuaternionSign) {
  // TUM writes qx qy qz qw; Eigen's constructor takes w first.
  const SE3d p = se3_from_tum(1, 2, 3, 0, 0, std::sin(0.25), std::cos(0.25));
  EXPECT_NEAR(rotation_angle(p.linear()), 0.5, 1e-12);
  EXPECT_LT((p * Vec3d::Zero() - Vec3d(1, 2, 3)).norm(), 1e-15);
  // q and -q are the same rotation; quat_of picks w >= 0.
  const SE3d n = se3_from_tum(0, 0, 0, 0, 0, -std::sin(0.25), -std::cos(0.25));
  EXPECT_LT((n.matrix() - se3_from_tum(0, 0, 0, 0, 0, std::sin(0.25), std::cos(0.25)).matrix()).norm(), 1e-12);
  EXPECT_GT(quat_of(n).w(), 0);
  // An unnormalised quaternion is normalised.
  const SE3d s = se3_from_tum(0, 0, 0, 0, 0, 2 * std::sin(0.25), 2 * std::cos(0.25));
  EXPECT_LT((s.matrix() - n.matrix()).norm(), 1e-12);
}

TEST(Se3, RelativeAngleAndDistance) {
  const SE3d a = se3_from_tum(1, 0, 0, 0, 0, 0, 1);
  const SE3d b = se3_from_tum(1, 3, 4, std::sin(0.15), 0, 0, std::cos(0.15));
  EXPECT_NEAR(rotation_angle_between(a, b), 0.3, 1e-12);
  EXPECT_NEAR(translation_between(a, b), 5.0, 1e-12);
}

}  // namespace
}  // namespace unislam
