// The tracking.* config section (paper 3.3, supp. A.1).
#pragma once

#include "core/status.h"
#include "slam/render/render_options.h"

namespace unislam {

// The `tracking.*` config section; each member is its config key. `enabled` and
// `constant_velocity` are honoured by the run loop (which pose tracking starts from, and whether
// it runs at all), the rest by the Tracker.
struct TrackingOptions {
  bool enabled = true;             // false: constant-velocity poses only (a broken-pipeline check)
  int iterations = 8;
  // Frame 1 starts from frame 0's pose: the constant-velocity prediction needs two earlier poses,
  // so the whole first inter-frame motion (on the synthetic paths up to 1.5 cm and 1.2 degrees,
  // more than 8 Adam steps of 1e-3-2e-3 can cover) is left to the optimiser. That frame is tracked
  // for this many iterations instead (0: tracking.iterations like every frame; docs/method.md,
  // "Tracking"). Not in the paper or the reference code.
  int iterations_without_velocity = 100;
  int rays = 2000;
  int edge_margin_px = 0;          // rays drawn from the image minus this border
  // Rays are drawn from every pixel (true; those without valid depth are sampled to the scene box
  // exit and take only L_rgb) or from the valid-depth pixels only (false).
  bool rays_without_depth = false;
  double lr_translation = 2e-3;
  double lr_rotation = 1e-3;
  render::LossWeights weights = render::LossWeights::tracking();
  render::Reweighting reweight = render::Reweighting::tracking();
  double outlier_factor = 10.0;    // drop rays whose depth residual exceeds this x median
  bool constant_velocity = true;   // initialise with T_{k-1} (T_{k-2}^-1 T_{k-1})
  // The pose Adam's moment decays (both parameter groups): the ESLAM code and the release use
  // beta1 = 0.5 for the pose (docs/method.md, "Tracking"), torch's default beta2.
  double adam_beta1 = 0.5;
  double adam_beta2 = 0.999;
  // A frame whose image uncertainty after the regular iterations exceeds beta_unc
  // (mapping.uncertainty_threshold) is tracked for (factor - 1) x iterations more with the same
  // Adam state: 2 is the release's doubling, 1 turns it off.
  int uncertain_iteration_factor = 1;
  // The renderer's tracking loss for these options, with the render section's mask threshold.
  render::LossConfig loss(const render::RenderOptions& render) const;
  Status Check() const;             // names the offending tracking.* key
};
}  // namespace unislam
