// Ray sampling (docs/method.md "Rendering", paper eq. 2-3 and Co-SLAM's depth-guided sampling):
// N_str stratified + N_imp near-surface samples for valid depth; for invalid depth, stratified
// to the ray's exit from the scene box, then N_imp samples from the normalised weights.
// Sample positions are ray parameters t with x = o + t d; when d has camera-frame z = 1, t is
// the z-depth the losses compare against.
#pragma once

#include <cstdint>

#include "core/rng.h"
#include "core/status.h"
#include "slam/render/render_options.h"

namespace unislam::render {


// n samples stratified in [lo, hi]: one per equal bin, at the bin centre (rng == nullptr) or
// uniformly jittered inside it. Ascending.
template <class T>
void sample_stratified(int n, T lo, T hi, Rng* rng, T* t);

// Valid depth: n_stratified stratified in [near, far_factor d] merged with n_surface in the surface band
// (stratified-jittered inside it), sorted ascending. t has samples_per_ray() entries.
template <class T>
void sample_depth_guided(const RenderOptions& cfg, T depth, Rng* rng, T* t);

// Invalid depth, second pass: given the stratified samples t_strat (n_stratified, bins of equal
// width over [lo, hi]) and their weights, draws n_surface samples by inverting the piecewise
// constant CDF of the normalised weights and merges them (sorted) into t.
template <class T>
void sample_from_weights(const RenderOptions& cfg, const T* t_strat, const T* w, T lo, T hi,
                         Rng* rng, T* t);

// Ray parameter where the ray o + t d leaves the box [lo, hi] (t >= 0), or 0 when it misses.
template <class T>
T ray_box_exit(const T o[3], const T d[3], const double lo[3], const double hi[3]);

}  // namespace unislam::render
