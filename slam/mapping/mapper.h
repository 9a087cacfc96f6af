// One mapping call (paper 3.4): joint optimisation of the scene field and, in bundle
// adjustment, the camera poses of a window of keyframes plus the current frame. Every frame of
// the window gets an equal share of each iteration's rays (the reference code's
// mapping_pixels // frames; docs/method.md, "One mapping call"), drawn uniformly from its own
// pixels: a keyframe's stored ones, every pixel of the current frame (whose invalid-depth
// pixels take the two-pass sampling path). The window's oldest pose is never optimised: that of
// its oldest keyframe with stored pixels (keyframe 0 in global BA), or the current frame's when
// no keyframe takes part; it anchors the window to the map around it. Both are the defaults of
// switches that restore the project's earlier rules for measurement: mapping.equal_ray_shares
// (false: a pooled draw) and mapping.fix_window_oldest (false: only keyframe 0 is held).
#pragma once

#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/mapping/mapping_options.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"

namespace unislam {


struct MapResult {
  int iterations = 0;
  double first_loss = 0, last_loss = 0;
  int poses_optimized = 0;
  int64_t rays_per_iteration = 0;
  // Rays each frame of the window drew over the call: keyframe_rays[j] for window[j] (0 for a
  // keyframe without stored pixels), current_rays for the current frame.
  std::vector<int64_t> keyframe_rays;
  int64_t current_rays = 0;
  // Iterations whose loss or gradients were not finite: no field or pose step was taken.
  int64_t skipped_nonfinite_steps = 0;
};

class Mapper {
 public:
  // `optimize_poses`: BA (keyframe and current poses move, never the window's oldest) or mapping
  // with fixed poses; the system builds one mapper of each kind from the same options.
  Mapper(const MappingOptions& options, bool optimize_poses)
      : opt_(options), optimize_poses_(optimize_poses) {}
  const MappingOptions& options() const { return opt_; }
  bool optimizes_poses() const { return optimize_poses_; }
  // Optimises the field over `window` (keyframe indices) and, when `current` is given, the
  // current frame with pose *current_pose. Refined poses are written back into `kfs` and
  // *current_pose. `current_is_first` fixes the current pose (the very first frame). The call
  // starts with optimizer->begin_call() (a fresh field Adam with mapping.field_optimizer
  // per_call, whose config the system sets), and a step whose loss or gradients are not finite
  // is skipped (counted in MapResult).
  MapResult run(field::SceneField<float>* field, field::FieldOptimizer<float>* optimizer,
                render::Renderer<float>& renderer, KeyframeDatabase* kfs, const std::vector<int>& window,
                const RgbdFrame* current, SE3d* current_pose, bool current_is_first, const PinholeCamera& cam,
                int iterations, Rng& rng);

 private:
  MappingOptions opt_;
  bool optimize_poses_ = true;
  render::RayBatch<float> rays_;
  render::RayGrads<float> grads_;
  std::vector<float> dcx_, dcy_, dcz_;
  std::vector<uint8_t> pose_rays_;
};

}  // namespace unislam
