// Co-visibility between the current frame and keyframes (paper eq. "covisibility", supp. A.3)
// and the keyframe windows of strategic bundle adjustment (paper 3.4): activated local BA over
// the most co-visible keyframes, and local loop-closure optimisation (LLCO).
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/se3.h"
#include "core/status.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/mapping/mapping_options.h"

namespace unislam {


// Points (world frame) sampled along rays of the current frame's valid-depth pixels; empty when
// the frame has no valid depth.
std::vector<Vec3d> covisibility_points(const RgbdFrame& frame, const PinholeCamera& cam,
                                       const SE3d& world_from_cam, const CovisibilityOptions& opt,
                                       Rng& rng);
// Fraction of points in front of the keyframe camera and inside its image minus the border.
double covisibility_score(const std::vector<Vec3d>& points_in_world, const PinholeCamera& cam,
                          const SE3d& keyframe_world_from_cam, const CovisibilityOptions& opt);
// Scores against every keyframe (0 for all when there are no points).
std::vector<double> covisibility_scores(const std::vector<Vec3d>& points_in_world, const PinholeCamera& cam,
                                        const KeyframeDatabase& kfs, const CovisibilityOptions& opt);

// Activated local BA window: up to `window - 1` keyframes that overlap the current frame (score
// > 0), the highest scores first (ties broken by the more recent keyframe), returned in
// increasing keyframe order; fewer, or none, when fewer overlap. The current frame is added by
// the caller. With `overlap_only` false (mapping.local_window_overlap_only) the highest scores
// fill the window even at 0, as this project did before it followed the reference code.
std::vector<int> select_local_window(const std::vector<double>& scores, int window, bool overlap_only = true);

struct LoopCandidate {
  bool found = false;
  int keyframe = -1;   // the loop keyframe
  double score = 0.0;
};
// LLCO trigger: the best-scoring keyframe older than `min_frame_gap` frames whose score exceeds
// tau_cov (0.95).
LoopCandidate detect_loop(const std::vector<double>& scores, const KeyframeDatabase& kfs, int current_frame,
                          double tau_cov, int min_frame_gap);
// LLCO window: the loop keyframe and every later keyframe.
std::vector<int> loop_window(const LoopCandidate& loop, const KeyframeDatabase& kfs);

}  // namespace unislam
