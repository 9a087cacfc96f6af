// SE(3) helpers: quaternion round trips, inverse, exp/log, constant velocity.
#include <gtest/gtest.h>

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

TEST(Se3, MatrixWithNonFiniteEntriesIsKeptAndFlagged) {
  Mat4d m = Mat4d::Identity();
  m(0, 0) = -std::numeric_limits<double>::infinity();
  const SE3d p = se3_from_matrix(m);
  EXPECT_FALSE(is_finite(p));
}

}  // namespace
}  // namespace unislam
