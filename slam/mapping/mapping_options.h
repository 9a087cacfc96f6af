// The `mapping.*` config section: the mapper (rays, pose learning rate, losses), the schedule of
// strategic BA (paper 3.4 algorithm box, with the bounds of docs/slam.md "Mapping work per
// frame"), the co-visibility test and the keyframe store. Each member is its config key; the
// Mapper, schedule_frame and the co-visibility functions read this struct directly.
#pragma once

#include <string>

#include "core/status.h"
#include "slam/render/render_options.h"

namespace unislam {

// Which bundle adjustments run (paper Table "impact_BA"): the key mapping.ba.
enum class BaStrategy { kNone, kGlobal, kLocal, kGlobalLocal, kGlobalLocalLlco };
const char* to_string(BaStrategy s);  // none | global | local | global+local | global+local+llco
Result<BaStrategy> parse_ba_strategy(const std::string& name);
inline bool uses_global_ba(BaStrategy s) {
  return s == BaStrategy::kGlobal || s == BaStrategy::kGlobalLocal || s == BaStrategy::kGlobalLocalLlco;
}
inline bool uses_local_ba(BaStrategy s) {
  return s == BaStrategy::kLocal || s == BaStrategy::kGlobalLocal || s == BaStrategy::kGlobalLocalLlco;
}
inline bool uses_llco(BaStrategy s) { return s == BaStrategy::kGlobalLocalLlco; }

// The field optimiser's lifetime (the key mapping.field_optimizer, docs/method.md "Mapping and
// strategic bundle adjustment"): kPersistent keeps one Adam for the whole run with
// tiny-cuda-nn's betas (0.9, 0.99) and eps 1e-15; kPerCall is the reference code's fresh torch
// Adam per mapping call: betas (0.9, 0.999), eps 1e-8, moments and step counts reset at the start
// of every mapping call.
enum class FieldOptimizerMode { kPersistent, kPerCall };
const char* to_string(FieldOptimizerMode m);  // persistent | per_call
Result<FieldOptimizerMode> parse_field_optimizer_mode(const std::string& name);

// Keys mapping.covisibility.pixels and mapping.covisibility.points_per_ray; the range and border
// are fixed by the method (supp. A.3).
struct CovisibilityOptions {
  int pixels = 50;              // valid-depth pixels sampled from the current frame
  int points_per_ray = 8;       // points along each ray ...
  double near_factor = 0.8;     // ... in [near_factor * d, d + far_offset_m]
  double far_offset_m = 0.5;
  double border_px = 20;        // a projection must land this far inside the image
  Status Check() const;
};

struct MappingOptions {
  int every = 4;                   // periodic (constant) mapping every n frames
  int rays = 4000;
  int iterations = 13;
  int first_frame_iterations = 200;
  double lr_grid = 5e-2;
  double lr_decoder = 5e-3;        // beta learns with the decoders
  double lr_pose = 1e-3;
  FieldOptimizerMode field_optimizer = FieldOptimizerMode::kPersistent;
  bool dense_grid_adam = false;  // every grid row steps every iteration (dense Adam; false: lazy)
  // The reference code's window details (docs/slam.md "Reference-code switches"); each false is
  // this project's earlier behaviour, kept so that the change can be measured.
  bool equal_ray_shares = true;           // false: rays drawn from the window's pooled pixels
  bool local_window_overlap_only = true;  // false: the top scores fill the window, even at 0
  bool fix_window_oldest = true;          // false: only keyframe 0 is held, local windows float
  bool non_keyframes_follow = true;       // false: frames that are not keyframes keep their tracked pose
  render::LossWeights weights = render::LossWeights::mapping();
  render::Reweighting reweight = render::Reweighting::mapping();
  // The colour loss weight of a ray without valid depth (1: the paper; see
  // render::LossConfig::rgb_weight_without_depth).
  double rgb_weight_without_depth = 1.0;
  double keyframe_pixel_fraction = 0.1;
  BaStrategy ba = BaStrategy::kGlobalLocalLlco;
  bool optimize_keyframe_poses = true;  // BA refines keyframe poses (never a window's oldest)
  double uncertainty_threshold = 1e-3;  // beta_unc: image-level uncertainty activating local BA
  int local_window = 20;           // up to 19 overlapping keyframes + the current frame
  int local_iteration_factor = 2;  // local BA / LLCO run this many times the iterations
  double loop_threshold = 0.95;    // tau_cov
  int loop_min_gap_frames = 100;
  // Bounds on the extra mapping of strategic BA; replace_periodic = false with both cooldowns
  // 0 is the paper's schedule.
  bool replace_periodic = false;     // a local BA / LLCO on a periodic-mapping frame replaces it
  // A frame whose tracking found more than this fraction of its valid-depth rays in unmapped
  // space (accumulated weight < 0.5) is mapped at once, as the periodic mapping would, instead of
  // waiting for the next periodic frame (beyond the paper; 0: off, the paper's fixed interval).
  double unmapped_fraction = 0;
  // A mapped frame's pixels that see something nearer than the map's surface by more than this
  // (m), where the map holds the space as empty, are left out of its mapping and of its keyframe:
  // a moving object does not train the static map (beyond the paper, slam/mapping/moving_mask.h;
  // 0: off, every pixel trains it, the paper).
  double moving_margin_m = 0;
  int local_ba_cooldown_frames = 0;  // frames after a local BA during which none is activated
  int llco_cooldown_frames = 0;      // frames after an LLCO during which none runs
  CovisibilityOptions covisibility;  // mapping.covisibility.*
  // The renderer's mapping loss for these options, with the render section's mask threshold.
  render::LossConfig loss(const render::RenderOptions& render) const;
  Status Check() const;              // names the offending mapping.* key
};

}  // namespace unislam
