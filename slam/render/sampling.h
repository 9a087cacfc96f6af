// Ray sampling (method.md "Rendering", paper eq. 2-3 and Co-SLAM's depth-guided sampling):
// N_str stratified + N_imp near-surface samples for valid depth; for invalid depth, stratified
// to the ray's exit from the scene box, then N_imp samples from the normalised weights.
// Sample positions are ray parameters t with x = o + t d; when d has camera-frame z = 1, t is
// the z-depth the losses compare against.
#pragma once

#include <cstdint>

#include "core/rng.h"
#include "core/status.h"

namespace unislam::render {

struct SamplingConfig {
  int n_strat = 32;                 // N_str
  int n_imp = 10;                   // N_imp
  double near_m = 0.0;              // stratified range starts here
  double far_factor = 1.2;          // stratified range ends at far_factor * depth
  double imp_halfwidth_tau = 1.5;   // surface samples in [d - 1.5 tau, d + 1.5 tau]
  double tau_m = 0.06;              // truncation distance
  double min_weight = 1e-5;         // added to each bin weight of the invalid-depth pass
  // Samples whose compositing weight w is <= this get no colour evaluation; samples that also
  // have no SDF loss and whose transmittance past them is <= this get no backward at all. 0
  // evaluates every sample (the exact path). docs/field.md bounds what the skipped ones carry.
  double weight_threshold = 0.0;
  int samples_per_ray() const { return n_strat + n_imp; }
  Status validate() const;
};

// n samples stratified in [lo, hi]: one per equal bin, at the bin centre (rng == nullptr) or
// uniformly jittered inside it. Ascending.
template <class T>
void sample_stratified(int n, T lo, T hi, Rng* rng, T* t);

// Valid depth: n_strat stratified in [near, far_factor d] merged with n_imp in the surface band
// (stratified-jittered inside it), sorted ascending. t has samples_per_ray() entries.
template <class T>
void sample_depth_guided(const SamplingConfig& cfg, T depth, Rng* rng, T* t);

// Invalid depth, second pass: given the stratified samples t_strat (n_strat, bins of equal
// width over [lo, hi]) and their weights, draws n_imp samples by inverting the piecewise
// constant CDF of the normalised weights and merges them (sorted) into t.
template <class T>
void sample_from_weights(const SamplingConfig& cfg, const T* t_strat, const T* w, T lo, T hi,
                         Rng* rng, T* t);

// Ray parameter where the ray o + t d leaves the box [lo, hi] (t >= 0), or 0 when it misses.
template <class T>
T ray_box_exit(const T o[3], const T d[3], const double lo[3], const double hi[3]);

}  // namespace unislam::render
