// SE(3) and SO(3) utilities.
#include "core/se3.h"

#include <Eigen/SVD>
#include <cmath>

namespace unislam {

SE3d se3_from_quat_trans(const Quatd& q, const Vec3d& t) {
  SE3d p = SE3d::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = t;
  return p;
}

SE3d se3_from_tum(double tx, double ty, double tz, double qx, double qy, double qz, double qw) {
  return se3_from_quat_trans(Quatd(qw, qx, qy, qz), Vec3d(tx, ty, tz));
}

Quatd quat_of(const SE3d& pose) {
  Quatd q(pose.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

SE3d se3_from_matrix(const Mat4d& m) {
  SE3d p = SE3d::Identity();
  const Mat3d r = m.block<3, 3>(0, 0);
  if (r.allFinite()) {
    Eigen::JacobiSVD<Mat3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3d rr = svd.matrixU() * svd.matrixV().transpose();
    if (rr.determinant() < 0) {
      Mat3d u = svd.matrixU();
      u.col(2) *= -1;
      rr = u * svd.matrixV().transpose();
    }
    p.linear() = rr;
  } else {
    p.linear() = r;  // keep non-finite entries: such a pose is data flagged by is_finite
  }
  p.translation() = m.block<3, 1>(0, 3);
  return p;
}

bool is_finite(const SE3d& pose) { return pose.matrix().allFinite(); }
bool is_finite(const Mat4d& m) { return m.allFinite(); }

double rotation_angle(const Mat3d& r) {
  // atan2 of (|axis * sin|, cos) is accurate at both ends, unlike acos((tr - 1) / 2).
  const Vec3d s(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const double sin2 = s.norm();  // 2 sin(theta)
  const double cos2 = r.trace() - 1.0;  // 2 cos(theta)
  return std::atan2(sin2, cos2);
}

double rotation_angle_between(const SE3d& a, const SE3d& b) {
  return rotation_angle(a.linear().transpose() * b.linear());
}

double translation_between(const SE3d& a, const SE3d& b) {
  return (a.translation() - b.translation()).norm();
}

Mat3d so3_exp(const Vec3d& phi) {
  const double theta = phi.norm();
  if (theta < 1e-12) {
    Mat3d k;
    k << 0, -phi.z(), phi.y(), phi.z(), 0, -phi.x(), -phi.y(), phi.x(), 0;
    return Mat3d::Identity() + k;
  }
  return Eigen::AngleAxisd(theta, phi / theta).toRotationMatrix();
}

Vec3d so3_log(const Mat3d& r) {
  Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

namespace {
Mat3d hat(const Vec3d& v) {
  Mat3d k;
  k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return k;
}
// Left Jacobian of SO(3).
Mat3d left_jacobian(const Vec3d& phi) {
  const double theta = phi.norm();
  const Mat3d k = hat(phi);
  if (theta < 1e-8) return Mat3d::Identity() + 0.5 * k;
  const double t2 = theta * theta;
  return Mat3d::Identity() + (1 - std::cos(theta)) / t2 * k + (theta - std::sin(theta)) / (t2 * theta) * k * k;
}
}  // namespace

SE3d se3_exp(const Eigen::Matrix<double, 6, 1>& twist) {
  const Vec3d rho = twist.head<3>();
  const Vec3d phi = twist.tail<3>();
  SE3d p = SE3d::Identity();
  p.linear() = so3_exp(phi);
  p.translation() = left_jacobian(phi) * rho;
  return p;
}

Eigen::Matrix<double, 6, 1> se3_log(const SE3d& pose) {
  const Vec3d phi = so3_log(pose.linear());
  Eigen::Matrix<double, 6, 1> out;
  out.head<3>() = left_jacobian(phi).inverse() * pose.translation();
  out.tail<3>() = phi;
  return out;
}

}  // namespace unislam
