// Internal to the renderer: what the phase files of one pass (Renderer::run, renderer.cpp)
// share: the tiling constants, the pass's Plan, the per-thread tile scratch. Not for callers.
//
//   renderer.cpp           the pass (plan, batch buffers, phases in order) and the public API
//   renderer_sample.cpp    sample: ray parameters and normalised positions
//   renderer_forward.cpp   geometry and appearance: encodings, SDF decoder, weights
//   renderer_select.cpp    classify and select: masks, loss sets, compact sample lists
//   renderer_losses.cpp    losses: colour decoder, compositing, the loss terms (loss_terms.h)
//                          and their backward through compositing and both decoders
//   renderer_backward.cpp  tables and rays: feature gradients into the tables and the rays
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "slam/render/renderer.h"

namespace unislam::render {

inline constexpr int64_t kRaysPerTile = 16;
inline constexpr int64_t kTilesPerChunk = 4;
inline constexpr uint8_t kUseColor = 1, kUseBackward = 2;

template <class T>
bool valid_depth(T d) {
  return d > T(0) && std::isfinite(d);
}

// Constants of one pass.
template <class T>
struct Renderer<T>::Plan {
  bool tracking = false;  // tracking losses: rays without valid depth take a loss only if the config says
  bool backward = false;  // a step: gradients flow
  bool params = false;    // d loss / d parameters (mapping)
  bool pose = false;      // d loss / d rays for some rays
  bool jitter = false;    // jittered samples
  bool render = false;    // every ray's colour is an output
  bool geometry_only = false;  // render without colour: depth and p only, no colour work at all
  const field::SceneField<T>* field = nullptr;
  field::SceneField<T>* grads_field = nullptr;
  const RayBatch<T>* rays = nullptr;
  const LossConfig* loss = nullptr;
  uint64_t seed = 0;
  RayGrads<T>* ray_grads = nullptr;
  const uint8_t* pose_rays = nullptr;
  int64_t R = 0, N = 0, num_tiles = 0, num_chunks = 0, block_tiles = 1, tile_len = 0;
  int S = 0, Kg = 0, Ka = 0;
  int64_t Hg = 0, Ha = 0;
  double box_lo[3] = {0, 0, 0}, box_hi[3] = {0, 0, 0};
  std::array<T, 3> inv_ext{};
  T beta = 0, tau = 0, tr_c = 0;
  double threshold = 0;
  // Scale of each mean's gradient (set by classify): 2 w_term / |set| (rgb also / 3).
  T k_rgb = 0, k_dep = 0, k_c = 0, k_t = 0, k_fs = 0;
  T rgb_weight_without_depth = 1;  // LossConfig::rgb_weight_without_depth
  T huber_rgb = 0, huber_depth = 0;  // LossConfig::huber_* (0: squared)
  const T* p_geo() const { return field->params().data() + field->geometry_grid_offset(); }
  const T* p_app() const { return field->params().data() + field->appearance_grid_offset(); }
  const T* p_gm() const { return field->params().data() + field->geometry_mlp_offset(); }
  const T* p_am() const { return field->params().data() + field->appearance_mlp_offset(); }
};

// Per-thread tile scratch (grows once; no allocation per ray or sample afterwards).
template <class T>
struct Renderer<T>::Scratch {
  std::vector<T> work_a, rgb, d_rgb, d_s, d_w, mlp;
  std::vector<T> rgb_c, d_rgb_c, feats_c, hidden_c, sdf_c, d_s_c;  // compact-list gathers
  std::vector<int64_t> local;  // a compact list's samples as offsets into its tile
  // Two-pass sampling of invalid-depth rays.
  std::vector<T> t0, px0, py0, pz0, feats0, work0, s0, w0;
  static void grow(std::vector<T>& v, int64_t n) {
    if (static_cast<int64_t>(v.size()) < n) v.resize(n);
  }
  static Scratch& get() {
    static thread_local Scratch s;
    return s;
  }
};

}  // namespace unislam::render
