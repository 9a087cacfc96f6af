// Pose parametrisation, rays from a pose and the pose backward (the chain rule is derived in
// docs/field.md; tests/slam/tracking/test_pose.cpp checks it against finite differences).
#include "slam/tracking/pose.h"

#include <cmath>

#include "core/status.h"

namespace unislam {

PoseParams PoseParams::from_se3(const SE3d& world_from_cam) {
  const Quatd q = quat_of(world_from_cam);
  PoseParams p;
  p.q = {q.w(), q.x(), q.y(), q.z()};
  const Vec3d t = world_from_cam.translation();
  p.t = {t.x(), t.y(), t.z()};
  return p;
}

SE3d PoseParams::to_se3() const {
  return se3_from_quat_trans(Quatd(q[0], q[1], q[2], q[3]), Vec3d(t[0], t[1], t[2]));
}

void quat_rotation(const double q[4], double R[3][3], double dR[4][3][3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) R[a][b] = m[a][b];
  if (!dR) return;
  const double dw[3][3] = {{0, -2 * z, 2 * y}, {2 * z, 0, -2 * x}, {-2 * y, 2 * x, 0}};
  const double dx[3][3] = {{0, 2 * y, 2 * z}, {2 * y, -4 * x, -2 * w}, {2 * z, 2 * w, -4 * x}};
  const double dy[3][3] = {{-4 * y, 2 * x, 2 * w}, {2 * x, 0, 2 * z}, {-2 * w, 2 * z, -4 * y}};
  const double dz[3][3] = {{-4 * z, -2 * w, 2 * x}, {2 * w, -4 * z, 2 * y}, {2 * x, 2 * y, 0}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      dR[0][a][b] = dw[a][b];
      dR[1][a][b] = dx[a][b];
      dR[2][a][b] = dy[a][b];
      dR[3][a][b] = dz[a][b];
    }
}

namespace {
void normalised(const std::array<double, 4>& q, double out[4], double* norm) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  UNISLAM_CHECK(n > 0 && std::isfinite(n), "pose quaternion must be non-zero and finite");
  for (int k = 0; k < 4; ++k) out[k] = q[k] / n;
  *norm = n;
}
}  // namespace

template <class T>
void rays_from_pose(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz, int64_t n,
                    render::RayBatch<T>* rays, int64_t offset) {
  double qn[4], norm;
  normalised(pose.q, qn, &norm);
  double R[3][3];
  quat_rotation(qn, R, nullptr);
  for (int64_t i = 0; i < n; ++i) {
    const double d[3] = {static_cast<double>(dcx[i]), static_cast<double>(dcy[i]),
                         static_cast<double>(dcz[i])};
    const int64_t k = offset + i;
    rays->ox[k] = static_cast<T>(pose.t[0]);
    rays->oy[k] = static_cast<T>(pose.t[1]);
    rays->oz[k] = static_cast<T>(pose.t[2]);
    rays->dx[k] = static_cast<T>(R[0][0] * d[0] + R[0][1] * d[1] + R[0][2] * d[2]);
    rays->dy[k] = static_cast<T>(R[1][0] * d[0] + R[1][1] * d[1] + R[1][2] * d[2]);
    rays->dz[k] = static_cast<T>(R[2][0] * d[0] + R[2][1] * d[1] + R[2][2] * d[2]);
  }
}

template <class T>
void pose_backward(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz,
                   const render::RayGrads<T>& g, int64_t begin, int64_t end, std::array<double, 4>* d_q,
                   std::array<double, 3>* d_t) {
  double qn[4], norm;
  normalised(pose.q, qn, &norm);
  double R[3][3], dR[4][3][3];
  quat_rotation(qn, R, dR);
  // d L / d R_ab = sum_rays d L / d dir_a * d_cam_b; d L / d t = sum d L / d origin.
  double M[3][3] = {}, gt[3] = {0, 0, 0};
  for (int64_t i = begin; i < end; ++i) {
    const double gd[3] = {static_cast<double>(g.d_dx[i]), static_cast<double>(g.d_dy[i]),
                          static_cast<double>(g.d_dz[i])};
    const double dc[3] = {static_cast<double>(dcx[i - begin]), static_cast<double>(dcy[i - begin]),
                          static_cast<double>(dcz[i - begin])};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] += gd[a] * dc[b];
    gt[0] += g.d_ox[i];
    gt[1] += g.d_oy[i];
    gt[2] += g.d_oz[i];
  }
  double gqn[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) gqn[k] += M[a][b] * dR[k][a][b];
  // Through the normalisation q_hat = q / |q|: d q_hat / d q = (I - q_hat q_hat^T) / |q|.
  const double dot = gqn[0] * qn[0] + gqn[1] * qn[1] + gqn[2] * qn[2] + gqn[3] * qn[3];
  for (int k = 0; k < 4; ++k) (*d_q)[k] = (gqn[k] - qn[k] * dot) / norm;
  for (int a = 0; a < 3; ++a) (*d_t)[a] = gt[a];
}


template void rays_from_pose<float>(const PoseParams&, const float*, const float*, const float*,
                                    int64_t, render::RayBatch<float>*, int64_t);
template void rays_from_pose<double>(const PoseParams&, const double*, const double*,
                                     const double*, int64_t, render::RayBatch<double>*, int64_t);
template void pose_backward<float>(const PoseParams&, const float*, const float*, const float*,
                                   const render::RayGrads<float>&, int64_t, int64_t,
                                   std::array<double, 4>*, std::array<double, 3>*);
template void pose_backward<double>(const PoseParams&, const double*, const double*,
                                    const double*, const render::RayGrads<double>&, int64_t, int64_t,
                                    std::array<double, 4>*, std::array<double, 3>*);

}  // namespace unislam
