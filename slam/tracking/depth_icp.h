// The geometric start of tracking (beyond the paper; docs/method.md, "Beyond the paper: tracking
// that holds on hard sequences"): multi-scale projective point-to-plane ICP of a frame's depth
// against a reference depth image (the previous frame's) whose pose is known. Each iteration
// projects the current frame's points into the reference image at the present estimate
// (projective association, no search), takes the reference point and normal there, and solves one
// Gauss-Newton step of the Huber-weighted point-to-plane residual n . (T p - q) for a twist; the
// pyramid goes coarse to fine so that the coarse levels take the large motions of a fast-motion
// burst, which the constant-velocity prediction misses and the neural tracker's small Adam steps
// cannot cover.
//
// Why not eval/icp.h: that one is point-to-point with a k-d tree over unordered vertices (the
// evaluation protocols' mesh alignment); depth images are ordered, so projective association costs
// one projection per point, and point-to-plane converges in a few iterations where point-to-point
// needs tens. Its convergence test (relative change of the inlier RMSE) is the same idea.
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam {

struct DepthIcpOptions {
  // Pyramid levels, coarsest first: level l halves the resolution l times. The finest level
  // used is the first whose width is <= finest_width_px (640x480 input: 320x240), so the cost
  // does not grow with the sensor's resolution.
  int levels = 3;
  int finest_width_px = 320;
  int iterations_per_level = 8;
  // A correspondence is used when the transformed point lies within this distance of the
  // reference point (metres), at the coarsest level; each finer level halves it down to
  // min_distance_m.
  double max_distance_m = 0.20;
  double min_distance_m = 0.04;
  double huber_m = 0.01;           // Huber threshold of the point-to-plane residual (metres)
  // From the second iteration of a level on, correspondences whose |residual| exceeds this many
  // robust standard deviations (1.4826 x the median |residual| of the previous iteration) are
  // left out: what moves between the two frames (a person walking) is not the camera's motion,
  // and where the static scene constrains a direction weakly, its pull would otherwise win.
  // 0: off.
  double trim_sigmas = 3.0;
  double max_depth_m = 10.0;       // depths beyond this are not used
  // Reference normals are not computed across depth jumps larger than this fraction of the
  // depth (flying pixels, object edges).
  double max_depth_jump_fraction = 0.05;
  double min_normal_z = 0.1;       // |n_z| below this (grazing surfaces) is not used
  // The result is valid when at least this fraction of the used points (finest level) found a
  // correspondence and the normal equations are well conditioned (each eigenvalue of J^T W J at
  // least min_eigenvalue_ratio of the largest).
  double min_inlier_fraction = 0.3;
  double min_eigenvalue_ratio = 1e-4;
  double convergence_twist = 1e-5;  // a level stops when |step| (m and rad together) is below
  // When the coarser levels' estimate lies within agree_m and agree_deg of the start, the finest
  // level is skipped and the result is not valid (agrees_with_start): the caller keeps its start
  // anyway where the two agree (tracking.icp_min_shift_*), and the finest level is most of the
  // cost. 0 and 0: always run every level.
  double agree_m = 0;
  double agree_deg = 0;
  Status Check() const;
};

struct DepthIcpResult {
  // The estimate: the start when !valid, except when agrees_with_start (the coarse levels'
  // estimate, so that the caller can record how far it is from the start).
  SE3d world_from_cam = SE3d::Identity();
  bool valid = false;
  int iterations = 0;         // Gauss-Newton steps over all levels
  double inlier_fraction = 0;  // finest level, last iteration
  double rmse_m = 0;           // RMS point-to-plane residual of the inliers, finest level
  int64_t inliers = 0;
  std::string why_invalid;     // empty when valid
  bool agrees_with_start = false;  // stopped before the finest level (DepthIcpOptions::agree_*)
};

// A frame's depth pyramid as ICP uses it, both as the frame aligned and as the next frame's
// reference: the finest level used first, each with its intrinsics and the points and normals
// in its camera frame (normal (0, 0, 0) where none). Building it is the depth part of the cost,
// so the run keeps the previous frame's.
struct DepthPyramid {
  struct Level {
    DepthImage depth;
    PinholeCamera cam;
    int w = 0, h = 0;
    std::vector<Vec3f> point, normal;
  };
  int width = 0, height = 0;  // of the input image
  std::vector<Level> levels;
};
DepthPyramid make_depth_pyramid(const DepthImage& depth_m, const PinholeCamera& cam, const DepthIcpOptions& opt);

// Aligns `depth_m` (the current frame, metres, 0 = invalid) to `ref_depth_m` taken at
// `ref_world_from_cam`, both with camera `cam`, starting from `init_world_from_cam`.
DepthIcpResult align_depth_icp(const DepthImage& depth_m, const DepthImage& ref_depth_m, const PinholeCamera& cam,
                               const SE3d& ref_world_from_cam, const SE3d& init_world_from_cam,
                               const DepthIcpOptions& opt);
// The same on pyramids made with the same options (the arithmetic is identical).
DepthIcpResult align_depth_icp(const DepthPyramid& cur, const DepthPyramid& ref, const SE3d& ref_world_from_cam,
                               const SE3d& init_world_from_cam, const DepthIcpOptions& opt);

// One pyramid step: each 2x2 block becomes the mean of its valid depths when they agree within
// max_jump_fraction of their minimum (else the minimum, the nearer surface), 0 when none is valid.
DepthImage downsample_depth(const DepthImage& d, double max_jump_fraction);
// The intrinsics of a 2x downsampled image (pixel centres at (2u + 0.5)).
PinholeCamera downsample_camera(const PinholeCamera& cam);

}  // namespace unislam
