// Per-frame camera tracking (paper 3.3, supp. A.1, algorithm box): starting from the
// constant-velocity prediction, optimise the camera-to-world quaternion and translation with
// Adam against the frozen map, redrawing rays each iteration from the image minus an edge margin,
// with the confidence-masked tracking losses; keep the pose with the lowest loss, and report the
// image-level uncertainty (mean pixel uncertainty beta_m) of the last iteration.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"
#include "slam/tracking/tracking_options.h"

namespace unislam {



struct TrackResult {
  SE3d world_from_cam = SE3d::Identity();
  bool tracked = false;           // false: no iteration had a loss term (no valid depth, or no
                                  // confident ray), init pose returned
  int iterations = 0;             // every iteration run, the extra ones included
  int extra_iterations = 0;       // added because the frame was uncertain (see Tracker)
  double best_loss = 0;
  double first_loss = 0;
  double image_uncertainty = 0;   // mean beta_m over the last iteration's rays
  int64_t rays_used = 0;          // rays with valid depth in the last iteration
  // Rays drawn and rays the uncertainty mask excluded from the tracking loss, summed over every
  // iteration of the frame (StepStats::rays and ::masked_rays): masked_rays / rays_drawn is the
  // frame's masked fraction in stats.json.
  int64_t rays_drawn = 0, masked_rays = 0;
  int skipped_nonfinite_steps = 0;  // iterations with a non-finite loss or gradient: no step
  // Diagnosis and the adaptive budget (beyond the paper; docs/slam.md, "Per frame"):
  double last_loss = 0;                // the last iteration's loss
  double last_step_m = 0, last_step_rad = 0;  // the last Adam update of the pose
  bool converged = false;              // stopped early: an update below tracking.converge_*
  // The regular budget was raised (tracking.escalate_*): the reason, empty when not.
  std::string escalation;
  int rays_per_iteration = 0;          // of the last iteration (raised by an escalation)
  // First iteration: valid-depth rays with accumulated weight below StepStats::kLowWeight over
  // the valid-depth rays (the frame looks into space the map has not filled).
  double unmapped_fraction = 0;
  double median_depth_residual_m = 0;  // the best iteration's median |rendered - measured depth|
};

// What may raise a frame's budget (TrackingOptions' escalate_* keys, read by Tracker::track).
struct TrackingHints {
  bool without_velocity = false;  // frame 1: no velocity known yet (see Tracker::track)
  bool large_motion = false;      // the start moved far from the constant-velocity prediction
};

// The tracking ray pool of a frame: row-major indices of the pixels inside the margin, those with
// valid depth only unless `without_depth` (tracking.rays_without_depth) admits every pixel.
std::vector<uint32_t> tracking_pixel_pool(const RgbdFrame& frame, int edge_margin_px, bool without_depth = false);

// Fills `rays` with `n` rays drawn uniformly from `pool` at the given pose; camera-frame
// directions go to dc* (for the pose backward).
void draw_frame_rays(const RgbdFrame& frame, const PinholeCamera& cam, const std::vector<uint32_t>& pool,
                     int n, const PoseParams& pose, Rng& rng, render::RayBatch<float>* rays,
                     std::vector<float>* dcx, std::vector<float>* dcy, std::vector<float>* dcz);

// Whether a step's loss has any term (a colour or depth ray, an SDF sample); a step without one
// (every ray masked as not confident) has loss 0 and takes no part in the best-loss selection.
bool has_loss_term(const render::StepStats& st);

class Tracker {
 public:
  // `uncertainty_threshold`: beta_unc (mapping.uncertainty_threshold), the image uncertainty
  // above which a frame gets tracking.uncertain_iteration_factor times the iterations; infinity
  // never extends (the schedule's test and this one compare the same value).
  explicit Tracker(const TrackingOptions& cfg,
                   double uncertainty_threshold = std::numeric_limits<double>::infinity())
      : cfg_(cfg), uncertainty_threshold_(uncertainty_threshold) {}
  const TrackingOptions& config() const { return cfg_; }
  double uncertainty_threshold() const { return uncertainty_threshold_; }
  // `without_velocity`: the start pose is the previous frame's only because no velocity is known
  // yet (frame 1 under tracking.constant_velocity); such a frame is tracked for
  // tracking.iterations_without_velocity iterations.
  TrackResult track(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                    const RgbdFrame& frame, const PinholeCamera& cam, const SE3d& init_world_from_cam,
                    Rng& rng, bool without_velocity = false) {
    return track(field, renderer, frame, cam, init_world_from_cam, rng, TrackingHints{without_velocity, false});
  }
  // `escalated`: start with the raised budget (a re-tracking from another start).
  TrackResult track(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                    const RgbdFrame& frame, const PinholeCamera& cam, const SE3d& init_world_from_cam,
                    Rng& rng, const TrackingHints& hints, bool escalated = false);
  // The tracking loss of each start on one set of tracking.rays rays (the same pixels and the
  // same sample jitter for every start, drawn from one seed taken from `rng`); infinity for a
  // start whose loss has no term. How tracking.init = icp picks between the constant-velocity
  // prediction and the ICP pose (beyond the paper).
  std::vector<double> start_losses(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                                   const RgbdFrame& frame, const PinholeCamera& cam,
                                   const std::vector<SE3d>& starts, Rng& rng);

 private:
  TrackingOptions cfg_;
  double uncertainty_threshold_;
  render::RayBatch<float> rays_;
  render::RayGrads<float> grads_;
  std::vector<float> dcx_, dcy_, dcz_;
};

}  // namespace unislam
