// The camera pose as tracking and bundle adjustment optimise it (docs/method.md "Tracking"): a
// camera-to-world quaternion (w, x, y, z), normalised in the forward pass, and a translation in
// metres; world rays from it, and the chain rule from per-ray gradients back to the pose.
#pragma once

#include <array>
#include <cstdint>

#include "core/se3.h"
#include "slam/render/renderer.h"

namespace unislam {

struct PoseParams {
  std::array<double, 4> q{1, 0, 0, 0};  // unnormalised quaternion, world_from_cam rotation
  std::array<double, 3> t{0, 0, 0};     // camera centre in the world frame, metres
  static PoseParams from_se3(const SE3d& world_from_cam);
  SE3d to_se3() const;
};

// Rotation matrix of the unit quaternion q_unit = (w, x, y, z) and, when dR is given, its
// partial derivatives d R / d q_k (k = w, x, y, z) treating the four entries as independent.
void quat_rotation(const double q_unit[4], double R[3][3], double dR[4][3][3]);

// World rays from camera-frame directions (z = 1): origin t, direction R(q/|q|) d_cam. Only the
// origin and direction fields of `rays` are written, at [offset, offset + n).
template <class T>
void rays_from_pose(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz, int64_t n,
                    render::RayBatch<T>* rays, int64_t offset = 0);

// d loss / d q (the four unnormalised entries) and d loss / d t from the per-ray gradients of
// rays [begin, end) built by rays_from_pose; dcx/dcy/dcz hold those rays' camera directions
// (dcx[0] belongs to ray begin).
template <class T>
void pose_backward(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz,
                   const render::RayGrads<T>& g, int64_t begin, int64_t end,
                   std::array<double, 4>* d_q, std::array<double, 3>* d_t);

}  // namespace unislam
