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

// What a mapping call optimises and works with, all owned by the caller: the scene field and
// its optimiser, the keyframes (the window's refined poses are written back into them), the
// renderer (its scratch buffers), the camera and the random stream the rays are drawn from.
struct MapContext {
  field::SceneField<float>& field;
  field::FieldOptimizer<float>& optimizer;
  render::Renderer<float>& renderer;
  KeyframeDatabase& keyframes;
  const PinholeCamera& cam;
  Rng& rng;
};

// One mapping call: the window (keyframe indices) and, when `current` is given, the current
// frame at world_from_current.
struct MapRequest {
  std::vector<int> window;
  const RgbdFrame* current = nullptr;  // not owned; null: the window's keyframes alone
  SE3d world_from_current = SE3d::Identity();
  // The current pose is held (the very first frame, which fixes the map's frame).
  bool fix_current_pose = false;
  // The current frame's pixels its rays may come from (row-major indices, ascending); null: all
  // (mapping.moving_margin_m leaves a moving object's pixels out).
  const std::vector<uint32_t>* current_pixels = nullptr;
  int iterations = 0;
};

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
  // The current frame's pose after the call: refined when it was optimised, else the request's.
  SE3d world_from_current = SE3d::Identity();
  double elapsed_s = 0;  // the call's wall time
};

// The mapper's per-iteration buffers, kept from call to call.
struct MapperBuffers {
  render::RayBatch<float> rays;
  render::RayGrads<float> grads;
  std::vector<float> dir_x, dir_y, dir_z;  // each ray's direction in the camera frame
  std::vector<uint8_t> pose_rays;           // 1: the ray's pose moves (spatial gradients wanted)
};

class Mapper {
 public:
  // `optimize_poses`: BA (keyframe and current poses move, never the window's oldest) or mapping
  // with fixed poses; the system builds one mapper of each kind from the same options.
  Mapper(const MappingOptions& options, bool optimize_poses)
      : opt_(options), optimize_poses_(optimize_poses) {}
  const MappingOptions& options() const { return opt_; }
  bool optimizes_poses() const { return optimize_poses_; }
  // Optimises ctx.field over the request's window and current frame for request.iterations
  // iterations; refined keyframe poses are written back into ctx.keyframes, the current pose is
  // MapResult::world_from_current. The call starts with optimizer.begin_call() (a fresh field
  // Adam with mapping.field_optimizer per_call, whose config the system sets), and a step whose
  // loss or gradients are not finite is skipped (counted in MapResult).
  MapResult run(const MapContext& ctx, const MapRequest& request);

 private:
  MappingOptions opt_;
  bool optimize_poses_ = true;
  MapperBuffers buffers_;
};

}  // namespace unislam
