// SE(3) helpers on Eigen. Poses are camera-to-world (`world_from_cam`), OpenCV camera axes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace unislam {

using SE3d = Eigen::Isometry3d;
using Vec3d = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Quatd = Eigen::Quaterniond;

// Pose from a (not necessarily normalised) quaternion and a translation.
SE3d se3_from_quat_trans(const Quatd& q, const Vec3d& t);
// Pose from TUM's order (tx ty tz qx qy qz qw).
SE3d se3_from_tum(double tx, double ty, double tz, double qx, double qy, double qz, double qw);
// Unit quaternion of a pose's rotation, with w >= 0 (a canonical sign for writers and tests).
Quatd quat_of(const SE3d& pose);
// Pose from a 4x4 matrix; the rotation block is re-orthonormalised (nearest rotation by SVD)
// so that text round-off in files does not leak a non-rigid transform.
SE3d se3_from_matrix(const Mat4d& m);
// a * b and a^-1 for rigid transforms (explicit names for readability at call sites).
inline SE3d compose(const SE3d& a, const SE3d& b) { return a * b; }
inline SE3d inverse(const SE3d& a) {
  SE3d r = SE3d::Identity();
  r.linear() = a.linear().transpose();
  r.translation() = -(a.linear().transpose() * a.translation());
  return r;
}
// True when every matrix entry is finite (ScanNet marks invalid poses with -inf).
bool is_finite(const SE3d& pose);
bool is_finite(const Mat4d& m);
// Rotation angle of a rotation matrix in radians, robust near 0 and pi.
double rotation_angle(const Mat3d& r);
// Angle and distance between two poses (relative motion a^-1 b).
double rotation_angle_between(const SE3d& a, const SE3d& b);
double translation_between(const SE3d& a, const SE3d& b);
// Exponential and logarithm maps (twist = [rho; phi], translation part first).
SE3d se3_exp(const Eigen::Matrix<double, 6, 1>& twist);
Eigen::Matrix<double, 6, 1> se3_log(const SE3d& pose);
// Rotation from axis-angle vector (so(3) exp).
Mat3d so3_exp(const Vec3d& phi);
Vec3d so3_log(const Mat3d& r);
// Constant-velocity prediction on SE(3): T_k = T_{k-1} (T_{k-2}^-1 T_{k-1}) (docs/method.md, Tracking).
// The rotation is re-normalised through its quaternion: where tracking does not correct the
// prediction (a map that explains nothing, tracking off), each frame composes the last two
// predictions, and the round-off of the products then grows geometrically (R^T R - I reached 2e-3
// after 60 frames), until the pose is no rotation at all.
inline SE3d constant_velocity(const SE3d& prev2, const SE3d& prev1) {
  SE3d next = prev1 * (inverse(prev2) * prev1);
  next.linear() = Quatd(next.linear()).normalized().toRotationMatrix();
  return next;
}

}  // namespace unislam
