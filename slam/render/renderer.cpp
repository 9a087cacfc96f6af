// The fused render -> loss -> backward pipeline over tiles of rays (performance.md levers:
// level-by-level encoding per tile, spatial gradient in the forward pass for tracking, no table
// scatter or weight products when the map is frozen, per-level ownership of table gradients).
//
// Phases of one step (R rays, S samples each, tiles of kRaysPerTile rays, chunks of tiles):
//  A  per tile: sample (two-pass for invalid depth), encode geometry, SDF decoder, weights.
//  -  serial:   confidence masks CF, outlier drop, set sizes (normalisers of every mean).
//  B  per tile: encode appearance, colour decoder, composite, losses, backward through
//               compositing and both decoders; weight gradients into per-chunk buffers,
//               feature gradients into batch buffers (mapping) or through the spatial Jacobian
//               into per-ray origin/direction gradients (pose).
//  C  per (grid, level): scatter the feature gradients into the table gradient, tiles in order.
//  -  reduce per-chunk buffers in chunk order (deterministic for any thread count).
#include "slam/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/parallel.h"

namespace unislam::render {

using field::SceneField;

namespace {
constexpr int64_t kRaysPerTile = 16;
constexpr int64_t kTilesPerChunk = 4;

template <class T>
bool valid_depth(T d) {
  return d > T(0) && std::isfinite(d);
}

// Per-thread tile scratch (grows once; no allocation per ray or sample afterwards).
template <class T>
struct TileScratch {
  std::vector<T> work_a, rgb, d_rgb, d_s, d_w, d_feats_g, d_feats_a, mlp;
  std::vector<T> dpx, dpy, dpz;
  // Two-pass sampling of invalid-depth rays.
  std::vector<T> t0, px0, py0, pz0, feats0, work0, s0, w0;
  static void grow(std::vector<T>& v, int64_t n) {
    if (static_cast<int64_t>(v.size()) < n) v.resize(n);
  }
};

template <class T>
TileScratch<T>& tile_scratch() {
  static thread_local TileScratch<T> s;
  return s;
}
}  // namespace

LossConfig LossConfig::tracking() {
  LossConfig c;
  c.w_rgb = 5;
  c.w_depth = 1;
  c.w_center = 200;
  c.w_tail = 50;
  c.w_fs = 10;
  c.cf_rgb = c.cf_depth = c.cf_sdf = true;
  c.drop_depth_outliers = true;
  return c;
}

LossConfig LossConfig::mapping() {
  LossConfig c;
  c.w_rgb = 5;
  c.w_depth = 0.1;
  c.w_center = 200;
  c.w_tail = 10;
  c.w_fs = 5;
  c.cf_rgb = false;
  c.cf_depth = c.cf_sdf = true;
  c.drop_depth_outliers = false;
  return c;
}

Status LossConfig::validate() const {
  for (double w : {w_rgb, w_depth, w_center, w_tail, w_fs})
    if (!(w >= 0) || !std::isfinite(w)) return Status::Error("loss weights must be finite and >= 0");
  if (!(center_frac > 0 && center_frac < 1)) return Status::Error("loss.center_frac must be in (0, 1)");
  if (!(cf_threshold >= 0)) return Status::Error("loss.cf_threshold must be >= 0");
  if (!(outlier_factor > 0)) return Status::Error("loss.outlier_factor must be > 0");
  return Status::Ok();
}

template <class T>
void RayBatch<T>::resize(int64_t n) {
  for (auto* v : {&ox, &oy, &oz, &dx, &dy, &dz, &r, &g, &b, &depth}) v->resize(n);
}

template <class T>
void RayGrads<T>::resize(int64_t n) {
  for (auto* v : {&d_ox, &d_oy, &d_oz, &d_dx, &d_dy, &d_dz}) v->assign(n, T(0));
}

template <class T>
Renderer<T>::Renderer(const SamplingConfig& cfg) : cfg_(cfg) {
  const Status s = cfg.validate();
  UNISLAM_CHECK(s.ok(), "SamplingConfig: " + s.message());
}

template <class T>
StepStats Renderer<T>::run(const SceneField<T>& field, SceneField<T>* grads_field,
                           const RayBatch<T>& rays, const LossConfig& loss, uint64_t seed,
                           bool tracking, bool want_param_grads, RayGrads<T>* ray_grads,
                           bool jitter, bool backward) {
  const Status ls = loss.validate();
  UNISLAM_CHECK(ls.ok(), "LossConfig: " + ls.message());
  const int64_t R = rays.size();
  const int S = cfg_.samples_per_ray();
  const int64_t N = R * S;
  const auto& geo = field.geometry_grid();
  const auto& app = field.appearance_grid();
  const auto& gmlp = field.geometry_mlp();
  const auto& amlp = field.appearance_mlp();
  const int Kg = geo.feature_dim(), Ka = app.feature_dim();
  const int64_t Hg = gmlp.workspace_size(1), Ha = amlp.workspace_size(1);
  const bool need_jac = backward && ray_grads != nullptr;
  want_param_grads = want_param_grads && backward && grads_field != nullptr;
  const T* params = field.params().data();
  const T* p_geo = params + field.geometry_grid_offset();
  const T* p_app = params + field.appearance_grid_offset();
  const T* p_gm = params + field.geometry_mlp_offset();
  const T* p_am = params + field.appearance_mlp_offset();
  const T beta = field.beta();
  const T tau = field.tau();
  const auto& fc = field.config();
  const double box_lo[3] = {fc.bounds_min_m[0], fc.bounds_min_m[1], fc.bounds_min_m[2]};
  const double box_hi[3] = {fc.bounds_max_m[0], fc.bounds_max_m[1], fc.bounds_max_m[2]};
  const std::array<T, 3> inv_ext = field.inv_extent();

  t_.resize(N);
  px_.resize(N);
  py_.resize(N);
  pz_.resize(N);
  feats_g_.resize(Kg * N);
  hidden_g_.resize(Hg * N);
  sdf_.resize(N);
  w_.resize(N);
  if (need_jac) jac_g_.resize(3 * Kg * N);
  if (want_param_grads) {
    d_feats_g_.resize(Kg * N);
    d_feats_a_.resize(Ka * N);
  }
  ray_p_.resize(R);
  ray_depth_.resize(R);
  ray_rgb_.resize(3 * R);
  ray_valid_.resize(R);
  ray_rgb_in_.resize(R);
  ray_depth_in_.resize(R);
  ray_sdf_in_.resize(R);
  if (ray_grads) ray_grads->resize(R);

  const int64_t num_tiles = (R + kRaysPerTile - 1) / kRaysPerTile;
  const int64_t num_chunks = parallel_chunk_count(0, num_tiles, kTilesPerChunk);
  const Rng base(seed);

  // ---- Phase A: sampling, geometry, weights ---------------------------------------------------
  parallel_for(0, num_tiles, kTilesPerChunk, [&](int64_t tb, int64_t te, int64_t) {
    TileScratch<T>& ws = tile_scratch<T>();
    for (int64_t tile = tb; tile < te; ++tile) {
      const int64_t r0 = tile * kRaysPerTile, r1 = std::min(R, r0 + kRaysPerTile);
      // Sampling. Invalid-depth rays: stratified to the box exit, weights, then importance.
      int64_t n_inv = 0;
      for (int64_t r = r0; r < r1; ++r) {
        ray_valid_[r] = valid_depth(rays.depth[r]) ? 1 : 0;
        if (!ray_valid_[r]) ++n_inv;
      }
      if (n_inv > 0) {
        const int ns = cfg_.n_strat;
        const int64_t mi = n_inv * ns;
        TileScratch<T>::grow(ws.t0, mi);
        TileScratch<T>::grow(ws.px0, mi);
        TileScratch<T>::grow(ws.py0, mi);
        TileScratch<T>::grow(ws.pz0, mi);
        TileScratch<T>::grow(ws.feats0, Kg * mi);
        TileScratch<T>::grow(ws.work0, Hg * mi);
        TileScratch<T>::grow(ws.s0, mi);
        TileScratch<T>::grow(ws.w0, mi);
        int64_t j = 0;
        for (int64_t r = r0; r < r1; ++r) {
          if (ray_valid_[r]) continue;
          Rng rng = base.fork(static_cast<uint64_t>(r));
          const T o[3] = {rays.ox[r], rays.oy[r], rays.oz[r]};
          const T d[3] = {rays.dx[r], rays.dy[r], rays.dz[r]};
          const T near = static_cast<T>(cfg_.near_m);
          const T far = std::max(ray_box_exit(o, d, box_lo, box_hi), near + T(1e-3));
          T* tj = ws.t0.data() + j * ns;
          sample_stratified(ns, near, far, jitter ? &rng : nullptr, tj);
          for (int k = 0; k < ns; ++k) {
            const int64_t q = j * ns + k;
            ws.px0[q] = (o[0] + tj[k] * d[0] - static_cast<T>(box_lo[0])) * inv_ext[0];
            ws.py0[q] = (o[1] + tj[k] * d[1] - static_cast<T>(box_lo[1])) * inv_ext[1];
            ws.pz0[q] = (o[2] + tj[k] * d[2] - static_cast<T>(box_lo[2])) * inv_ext[2];
          }
          ++j;
        }
        geo.forward(p_geo, ws.px0.data(), ws.py0.data(), ws.pz0.data(), mi, ws.feats0.data(), mi);
        gmlp.forward(p_gm, ws.feats0.data(), mi, ws.work0.data(), ws.s0.data());
        j = 0;
        for (int64_t r = r0; r < r1; ++r) {
          if (ray_valid_[r]) continue;
          // The jitter stream continues after the stratified draws of this ray.
          Rng rng = base.fork(static_cast<uint64_t>(r));
          if (jitter)
            for (int k = 0; k < ns; ++k) rng.uniform();
          const T o[3] = {rays.ox[r], rays.oy[r], rays.oz[r]};
          const T d[3] = {rays.dx[r], rays.dy[r], rays.dz[r]};
          const T near = static_cast<T>(cfg_.near_m);
          const T far = std::max(ray_box_exit(o, d, box_lo, box_hi), near + T(1e-3));
          composite_weights(ws.s0.data() + j * ns, ns, beta, ws.w0.data() + j * ns);
          sample_from_weights(cfg_, ws.t0.data() + j * ns, ws.w0.data() + j * ns, near, far,
                              jitter ? &rng : nullptr, t_.data() + r * S);
          ++j;
        }
      }
      for (int64_t r = r0; r < r1; ++r) {
        if (!ray_valid_[r]) continue;
        Rng rng = base.fork(static_cast<uint64_t>(r));
        sample_depth_guided(cfg_, rays.depth[r], jitter ? &rng : nullptr, t_.data() + r * S);
      }
      // Sample positions, normalised into the grid's unit cube.
      for (int64_t r = r0; r < r1; ++r) {
        const T ox = rays.ox[r], oy = rays.oy[r], oz = rays.oz[r];
        const T dx = rays.dx[r], dy = rays.dy[r], dz = rays.dz[r];
        for (int k = 0; k < S; ++k) {
          const int64_t q = r * S + k;
          const T t = t_[q];
          px_[q] = (ox + t * dx - static_cast<T>(box_lo[0])) * inv_ext[0];
          py_[q] = (oy + t * dy - static_cast<T>(box_lo[1])) * inv_ext[1];
          pz_[q] = (oz + t * dz - static_cast<T>(box_lo[2])) * inv_ext[2];
        }
      }
    }
  });
  // Encodings level by level over large contiguous blocks of tiles (one per thread), so each
  // level's table stays cache resident while the block streams through it; then the decoder
  // and the weights per tile. Per-sample results do not depend on the blocking.
  const int64_t tile_len = kRaysPerTile * S;
  const int64_t block_tiles = std::max<int64_t>(1, (num_tiles + num_threads() - 1) / num_threads());
  feats_a_.resize(Ka * N);
  if (need_jac) jac_a_.resize(3 * Ka * N);
  parallel_for(0, num_tiles, block_tiles, [&](int64_t tb, int64_t te, int64_t) {
    const int64_t sb = tb * tile_len, se = std::min(N, te * tile_len);
    geo.forward_tiled(p_geo, px_.data() + sb, py_.data() + sb, pz_.data() + sb, se - sb, tile_len,
                      feats_g_.data() + sb * Kg, need_jac ? jac_g_.data() + sb * 3 * Kg : nullptr);
    app.forward_tiled(p_app, px_.data() + sb, py_.data() + sb, pz_.data() + sb, se - sb, tile_len,
                      feats_a_.data() + sb * Ka, need_jac ? jac_a_.data() + sb * 3 * Ka : nullptr);
    for (int64_t tile = tb; tile < te; ++tile) {
      const int64_t r0 = tile * kRaysPerTile, r1 = std::min(R, r0 + kRaysPerTile);
      const int64_t s0 = r0 * S, m = (r1 - r0) * S;
      gmlp.forward(p_gm, feats_g_.data() + s0 * Kg, m, hidden_g_.data() + s0 * Hg, sdf_.data() + s0);
      for (int64_t r = r0; r < r1; ++r) {
        const int64_t q = r * S;
        ray_p_[r] = composite_weights(sdf_.data() + q, S, beta, w_.data() + q);
        T d = 0;
        for (int k = 0; k < S; ++k) d += w_[q + k] * t_[q + k];
        ray_depth_[r] = d;
      }
    }
  });

  // ---- Masks and set sizes ----------------------------------------------------------------------
  StepStats st;
  st.rays = R;
  std::vector<uint8_t> keep(R, 1);
  if (loss.drop_depth_outliers) {
    std::vector<T> res;
    res.reserve(R);
    for (int64_t r = 0; r < R; ++r)
      if (ray_valid_[r]) res.push_back(std::abs(rays.depth[r] - ray_depth_[r]));
    if (!res.empty()) {
      auto mid = res.begin() + static_cast<int64_t>(res.size()) / 2;
      std::nth_element(res.begin(), mid, res.end());
      const T limit = static_cast<T>(loss.outlier_factor) * *mid;
      for (int64_t r = 0; r < R; ++r)
        if (ray_valid_[r] && std::abs(rays.depth[r] - ray_depth_[r]) > limit) {
          keep[r] = 0;
          ++st.dropped_rays;
        }
    }
  }
  const T tr_c = static_cast<T>(loss.center_frac) * tau;
  double unc_sum = 0;
  int64_t unc_count = 0;
  for (int64_t r = 0; r < R; ++r) {
    const bool valid = ray_valid_[r] != 0;
    const T one_minus_p = T(1) - ray_p_[r];
    const T beta_m = one_minus_p * one_minus_p;
    const bool cf = beta_m <= static_cast<T>(loss.cf_threshold);
    if (valid) ++st.valid_depth_rays;
    if (!tracking || valid) {
      unc_sum += beta_m;
      ++unc_count;
      if (cf) ++st.confident_rays;
    }
    const bool base_in = keep[r] && (valid || !tracking);
    ray_rgb_in_[r] = base_in && (!loss.cf_rgb || cf);
    ray_depth_in_[r] = valid && keep[r] && (!loss.cf_depth || cf);
    ray_sdf_in_[r] = valid && keep[r] && (!loss.cf_sdf || cf);
    st.rgb_rays += ray_rgb_in_[r];
    st.depth_rays += ray_depth_in_[r];
    if (ray_sdf_in_[r]) {
      for (int k = 0; k < S; ++k) {
        const T b = rays.depth[r] - t_[r * S + k];
        if (std::abs(b) <= tr_c)
          ++st.center_samples;
        else if (std::abs(b) <= tau)
          ++st.tail_samples;
        else if (b > tau)
          ++st.fs_samples;
      }
    }
  }
  st.mean_pixel_uncertainty = unc_count ? unc_sum / unc_count : 0.0;
  // Scale factors of each mean (empty sets contribute 0, never NaN).
  auto inv = [](int64_t n) { return n > 0 ? 1.0 / static_cast<double>(n) : 0.0; };
  const T k_rgb = static_cast<T>(loss.w_rgb * 2.0 * inv(st.rgb_rays) / 3.0);
  const T k_dep = static_cast<T>(loss.w_depth * 2.0 * inv(st.depth_rays));
  const T k_c = static_cast<T>(loss.w_center * 2.0 * inv(st.center_samples));
  const T k_t = static_cast<T>(loss.w_tail * 2.0 * inv(st.tail_samples));
  const T k_fs = static_cast<T>(loss.w_fs * 2.0 * inv(st.fs_samples));

  // ---- Phase B: appearance, losses, backward ---------------------------------------------------
  const int64_t Pgm = gmlp.num_params(), Pam = amlp.num_params();
  const int64_t Pchunk = Pgm + Pam + 1;
  constexpr int kLossTerms = 5;
  chunk_losses_.assign(num_chunks * kLossTerms, 0.0);
  if (want_param_grads) chunk_grads_.assign(num_chunks * Pchunk, T(0));
  parallel_for(0, num_tiles, kTilesPerChunk, [&](int64_t tb, int64_t te, int64_t chunk) {
    TileScratch<T>& ws = tile_scratch<T>();
    double* lsum = chunk_losses_.data() + chunk * kLossTerms;
    T* cg = want_param_grads ? chunk_grads_.data() + chunk * Pchunk : nullptr;
    for (int64_t tile = tb; tile < te; ++tile) {
      const int64_t r0 = tile * kRaysPerTile, r1 = std::min(R, r0 + kRaysPerTile);
      const int64_t s0 = r0 * S, m = (r1 - r0) * S;
      const T* feats_a = feats_a_.data() + s0 * Ka;
      TileScratch<T>::grow(ws.work_a, Ha * m);
      TileScratch<T>::grow(ws.rgb, 3 * m);
      amlp.forward(p_am, feats_a, m, ws.work_a.data(), ws.rgb.data());
      if (backward) {
        TileScratch<T>::grow(ws.d_rgb, 3 * m);
        TileScratch<T>::grow(ws.d_s, m);
        TileScratch<T>::grow(ws.d_w, S);
      }
      T d_beta = 0;
      for (int64_t r = r0; r < r1; ++r) {
        const int64_t q = r * S, lq = (r - r0) * S;
        const RayOutputs<T> out = composite_outputs(w_.data() + q, t_.data() + q, ws.rgb.data() + lq, m, S);
        for (int c = 0; c < 3; ++c) ray_rgb_[3 * r + c] = out.rgb[c];
        const T target[3] = {rays.r[r], rays.g[r], rays.b[r]};
        RayOutputs<T> g;
        if (ray_rgb_in_[r]) {
          for (int c = 0; c < 3; ++c) {
            const T e = out.rgb[c] - target[c];
            lsum[0] += static_cast<double>(e * e);
            g.rgb[c] = k_rgb * e;
          }
        }
        if (ray_depth_in_[r]) {
          const T e = out.depth - rays.depth[r];
          lsum[1] += static_cast<double>(e * e);
          g.depth = k_dep * e;
        }
        T* d_s = backward ? ws.d_s.data() + lq : nullptr;
        if (backward) {
          composite_outputs_backward(w_.data() + q, t_.data() + q, ws.rgb.data() + lq, m, S, out, g,
                                     ws.d_w.data(), ws.d_rgb.data() + lq);
          composite_weights_backward(sdf_.data() + q, w_.data() + q, S, beta, ws.d_w.data(), d_s,
                                     &d_beta);
        }
        if (ray_sdf_in_[r]) {
          for (int k = 0; k < S; ++k) {
            const T b = rays.depth[r] - t_[q + k];
            const T s = sdf_[q + k];
            if (std::abs(b) <= tr_c) {
              const T e = s * tau - b;
              lsum[2] += static_cast<double>(e * e);
              if (d_s) d_s[k] += k_c * e * tau;
            } else if (std::abs(b) <= tau) {
              const T e = s * tau - b;
              lsum[3] += static_cast<double>(e * e);
              if (d_s) d_s[k] += k_t * e * tau;
            } else if (b > tau) {
              const T e = s - T(1);
              lsum[4] += static_cast<double>(e * e);
              if (d_s) d_s[k] += k_fs * e;
            }
          }
        }
      }
      if (!backward) continue;
      // Decoders backward: input gradients always (pose or tables), weight gradients in mapping.
      T* dfg = want_param_grads ? d_feats_g_.data() + s0 * Kg : nullptr;
      T* dfa = want_param_grads ? d_feats_a_.data() + s0 * Ka : nullptr;
      if (!dfg) {
        TileScratch<T>::grow(ws.d_feats_g, Kg * m);
        TileScratch<T>::grow(ws.d_feats_a, Ka * m);
        dfg = ws.d_feats_g.data();
        dfa = ws.d_feats_a.data();
      }
      TileScratch<T>::grow(ws.mlp, std::max(amlp.scratch_size(m), gmlp.scratch_size(m)));
      amlp.backward(p_am, feats_a, ws.work_a.data(), ws.rgb.data(), ws.d_rgb.data(), m,
                    dfa, cg ? cg + Pgm : nullptr, ws.mlp.data());
      gmlp.backward(p_gm, feats_g_.data() + s0 * Kg, hidden_g_.data() + s0 * Hg, sdf_.data() + s0,
                    ws.d_s.data(), m, dfg, cg, ws.mlp.data());
      if (cg) cg[Pgm + Pam] += d_beta;
      if (need_jac) {
        TileScratch<T>::grow(ws.dpx, m);
        TileScratch<T>::grow(ws.dpy, m);
        TileScratch<T>::grow(ws.dpz, m);
        geo.spatial_backward(jac_g_.data() + s0 * 3 * Kg, dfg, m, m, ws.dpx.data(), ws.dpy.data(),
                             ws.dpz.data(), false);
        app.spatial_backward(jac_a_.data() + s0 * 3 * Ka, dfa, m, m, ws.dpx.data(), ws.dpy.data(),
                             ws.dpz.data(), true);
        // x = o + t d: d x / d o = I, d x / d d = t I; p = (x - lo) / extent per axis.
        for (int64_t r = r0; r < r1; ++r) {
          T go[3] = {0, 0, 0}, gd[3] = {0, 0, 0};
          for (int k = 0; k < S; ++k) {
            const int64_t lq = (r - r0) * S + k;
            const T t = t_[r * S + k];
            const T gx = ws.dpx[lq] * inv_ext[0], gy = ws.dpy[lq] * inv_ext[1],
                    gz = ws.dpz[lq] * inv_ext[2];
            go[0] += gx;
            go[1] += gy;
            go[2] += gz;
            gd[0] += t * gx;
            gd[1] += t * gy;
            gd[2] += t * gz;
          }
          ray_grads->d_ox[r] = go[0];
          ray_grads->d_oy[r] = go[1];
          ray_grads->d_oz[r] = go[2];
          ray_grads->d_dx[r] = gd[0];
          ray_grads->d_dy[r] = gd[1];
          ray_grads->d_dz[r] = gd[2];
        }
      }
    }
  });

  // ---- Phase C: table gradients, one (grid, level) per task -----------------------------------
  if (want_param_grads) {
    const int L = geo.num_levels();
    T* grads = grads_field->grads().data();
    parallel_for(0, 2 * L, 1, [&](int64_t j0, int64_t j1, int64_t) {
      for (int64_t j = j0; j < j1; ++j) {
        const bool is_geo = j < L;
        const auto& grid = is_geo ? geo : app;
        const int l = static_cast<int>(is_geo ? j : j - L);
        const int K = is_geo ? Kg : Ka;
        const T* dfeat = is_geo ? d_feats_g_.data() : d_feats_a_.data();
        T* g = grads + (is_geo ? field.geometry_grid_offset() : field.appearance_grid_offset());
        field::TouchedRows* touched =
            is_geo ? &grads_field->geometry_touched() : &grads_field->appearance_touched();
        for (int64_t tile = 0; tile < num_tiles; ++tile) {
          const int64_t r0 = tile * kRaysPerTile, r1 = std::min(R, r0 + kRaysPerTile);
          const int64_t s0 = r0 * S, m = (r1 - r0) * S;
          grid.backward(px_.data() + s0, py_.data() + s0, pz_.data() + s0, m, dfeat + s0 * K, m, l,
                        l + 1, g, touched);
        }
      }
    });
    // Decoder and beta gradients: per-chunk partial sums reduced in chunk order.
    T* g_gm = grads + field.geometry_mlp_offset();
    T* g_am = grads + field.appearance_mlp_offset();
    for (int64_t c = 0; c < num_chunks; ++c) {
      const T* cg = chunk_grads_.data() + c * Pchunk;
      for (int64_t k = 0; k < Pgm; ++k) g_gm[k] += cg[k];
      for (int64_t k = 0; k < Pam; ++k) g_am[k] += cg[Pgm + k];
      grads[field.beta_offset()] += cg[Pgm + Pam];
    }
  }

  double sums[kLossTerms] = {0, 0, 0, 0, 0};
  for (int64_t c = 0; c < num_chunks; ++c)
    for (int k = 0; k < kLossTerms; ++k) sums[k] += chunk_losses_[c * kLossTerms + k];
  st.rgb = sums[0] * inv(st.rgb_rays) / 3.0;
  st.depth = sums[1] * inv(st.depth_rays);
  st.center = sums[2] * inv(st.center_samples);
  st.tail = sums[3] * inv(st.tail_samples);
  st.fs = sums[4] * inv(st.fs_samples);
  st.loss = loss.w_rgb * st.rgb + loss.w_depth * st.depth + loss.w_center * st.center +
            loss.w_tail * st.tail + loss.w_fs * st.fs;
  return st;
}

template <class T>
StepStats Renderer<T>::tracking_step(const SceneField<T>& field, const RayBatch<T>& rays,
                                     const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads) {
  return run(field, nullptr, rays, loss, seed, /*tracking=*/true, /*params=*/false, ray_grads,
             /*jitter=*/true, /*backward=*/true);
}

template <class T>
StepStats Renderer<T>::mapping_step(SceneField<T>* field, const RayBatch<T>& rays,
                                    const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads) {
  return run(*field, field, rays, loss, seed, /*tracking=*/false, /*params=*/true, ray_grads,
             /*jitter=*/true, /*backward=*/true);
}

template <class T>
StepStats Renderer<T>::evaluate_loss(const SceneField<T>& field, const RayBatch<T>& rays,
                                     const LossConfig& loss, uint64_t seed, bool tracking) {
  return run(field, nullptr, rays, loss, seed, tracking, false, nullptr, /*jitter=*/true,
             /*backward=*/false);
}

template <class T>
void Renderer<T>::render_rays(const SceneField<T>& field, const RayBatch<T>& rays,
                              RayRenders<T>* out, const uint64_t* jitter_seed) {
  LossConfig lc;
  run(field, nullptr, rays, lc, jitter_seed ? *jitter_seed : 0, false, false, nullptr,
      /*jitter=*/jitter_seed != nullptr, /*backward=*/false);
  const int64_t R = rays.size();
  const int S = cfg_.samples_per_ray();
  for (auto* v : {&out->r, &out->g, &out->b, &out->depth, &out->p, &out->beta_m, &out->depth_std})
    v->resize(R);
  for (int64_t r = 0; r < R; ++r) {
    out->r[r] = ray_rgb_[3 * r];
    out->g[r] = ray_rgb_[3 * r + 1];
    out->b[r] = ray_rgb_[3 * r + 2];
    const RayOutputs<T> o = composite_outputs<T>(w_.data() + r * S, t_.data() + r * S, nullptr, 0, S);
    out->depth[r] = o.depth;
    // p = 1 - exp(-sum sigma) exactly as the confidence mask of the steps sees it.
    out->p[r] = ray_p_[r];
    out->beta_m[r] = (T(1) - ray_p_[r]) * (T(1) - ray_p_[r]);
    out->depth_std[r] = o.depth_std;
  }
}

template <class T>
RenderedImage Renderer<T>::render_image(const SceneField<T>& field, const PinholeCamera& camera,
                                        const SE3d& world_from_cam, const DepthImage* depth_guide) {
  RenderedImage img;
  const int W = camera.width, H = camera.height;
  img.rgb = ImageF(W, H, 3);
  img.depth = DepthImage(W, H, 1);
  img.uncertainty = ImageF(W, H, 1);
  img.depth_std = ImageF(W, H, 1);
  const Mat3d rot = world_from_cam.linear();
  const Vec3d o = world_from_cam.translation();
  const int rows_per_batch = std::max(1, 8192 / std::max(1, W));
  RayBatch<T> batch;
  RayRenders<T> out;
  for (int y0 = 0; y0 < H; y0 += rows_per_batch) {
    const int y1 = std::min(H, y0 + rows_per_batch);
    batch.resize(int64_t{y1 - y0} * W);
    int64_t k = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < W; ++x, ++k) {
        const Vec3d dc((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
        const Vec3d dw = rot * dc;
        batch.ox[k] = static_cast<T>(o.x());
        batch.oy[k] = static_cast<T>(o.y());
        batch.oz[k] = static_cast<T>(o.z());
        batch.dx[k] = static_cast<T>(dw.x());
        batch.dy[k] = static_cast<T>(dw.y());
        batch.dz[k] = static_cast<T>(dw.z());
        batch.r[k] = batch.g[k] = batch.b[k] = 0;
        batch.depth[k] = depth_guide && depth_guide->width == W && depth_guide->height == H
                             ? static_cast<T>(depth_guide->at(x, y))
                             : T(0);
      }
    }
    render_rays(field, batch, &out);
    k = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < W; ++x, ++k) {
        img.rgb.at(x, y, 0) = static_cast<float>(out.r[k]);
        img.rgb.at(x, y, 1) = static_cast<float>(out.g[k]);
        img.rgb.at(x, y, 2) = static_cast<float>(out.b[k]);
        img.depth.at(x, y) = static_cast<float>(out.depth[k]);
        img.uncertainty.at(x, y) = static_cast<float>(out.beta_m[k]);
        img.depth_std.at(x, y) = static_cast<float>(out.depth_std[k]);
      }
    }
  }
  return img;
}

// ---- pose ---------------------------------------------------------------------------------------
PoseParams PoseParams::from_se3(const SE3d& world_from_cam) {
  const Quatd q = quat_of(world_from_cam);
  PoseParams p;
  p.q = {q.w(), q.x(), q.y(), q.z()};
  const Vec3d t = world_from_cam.translation();
  p.t = {t.x(), t.y(), t.z()};
  return p;
}

SE3d PoseParams::to_se3() const {
  return se3_from_quat_trans(Quatd(q[0], q[1], q[2], q[3]), Vec3d(t[0], t[1], t[2]));
}

namespace {
// Rotation of the unit quaternion (w, x, y, z) and its partial derivatives d R / d q_k.
void quat_rotation(const double q[4], double R[3][3], double dR[4][3][3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) R[a][b] = m[a][b];
  if (!dR) return;
  const double dw[3][3] = {{0, -2 * z, 2 * y}, {2 * z, 0, -2 * x}, {-2 * y, 2 * x, 0}};
  const double dx[3][3] = {{0, 2 * y, 2 * z}, {2 * y, -4 * x, -2 * w}, {2 * z, 2 * w, -4 * x}};
  const double dy[3][3] = {{-4 * y, 2 * x, 2 * w}, {2 * x, 0, 2 * z}, {-2 * w, 2 * z, -4 * y}};
  const double dz[3][3] = {{-4 * z, -2 * w, 2 * x}, {2 * w, -4 * z, 2 * y}, {2 * x, 2 * y, 0}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      dR[0][a][b] = dw[a][b];
      dR[1][a][b] = dx[a][b];
      dR[2][a][b] = dy[a][b];
      dR[3][a][b] = dz[a][b];
    }
}

void normalised(const std::array<double, 4>& q, double out[4], double* norm) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  UNISLAM_CHECK(n > 0 && std::isfinite(n), "pose quaternion must be non-zero and finite");
  for (int k = 0; k < 4; ++k) out[k] = q[k] / n;
  *norm = n;
}
}  // namespace

template <class T>
void rays_from_pose(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz, int64_t n,
                    RayBatch<T>* rays, int64_t offset) {
  double qn[4], norm;
  normalised(pose.q, qn, &norm);
  double R[3][3];
  quat_rotation(qn, R, nullptr);
  for (int64_t i = 0; i < n; ++i) {
    const double d[3] = {static_cast<double>(dcx[i]), static_cast<double>(dcy[i]),
                         static_cast<double>(dcz[i])};
    const int64_t k = offset + i;
    rays->ox[k] = static_cast<T>(pose.t[0]);
    rays->oy[k] = static_cast<T>(pose.t[1]);
    rays->oz[k] = static_cast<T>(pose.t[2]);
    rays->dx[k] = static_cast<T>(R[0][0] * d[0] + R[0][1] * d[1] + R[0][2] * d[2]);
    rays->dy[k] = static_cast<T>(R[1][0] * d[0] + R[1][1] * d[1] + R[1][2] * d[2]);
    rays->dz[k] = static_cast<T>(R[2][0] * d[0] + R[2][1] * d[1] + R[2][2] * d[2]);
  }
}

template <class T>
void pose_backward(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz,
                   const RayGrads<T>& g, int64_t begin, int64_t end, std::array<double, 4>* d_q,
                   std::array<double, 3>* d_t) {
  double qn[4], norm;
  normalised(pose.q, qn, &norm);
  double R[3][3], dR[4][3][3];
  quat_rotation(qn, R, dR);
  // d L / d R_ab = sum_rays d L / d dir_a * d_cam_b; d L / d t = sum d L / d origin.
  double M[3][3] = {}, gt[3] = {0, 0, 0};
  for (int64_t i = begin; i < end; ++i) {
    const double gd[3] = {static_cast<double>(g.d_dx[i]), static_cast<double>(g.d_dy[i]),
                          static_cast<double>(g.d_dz[i])};
    const double dc[3] = {static_cast<double>(dcx[i - begin]), static_cast<double>(dcy[i - begin]),
                          static_cast<double>(dcz[i - begin])};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] += gd[a] * dc[b];
    gt[0] += g.d_ox[i];
    gt[1] += g.d_oy[i];
    gt[2] += g.d_oz[i];
  }
  double gqn[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) gqn[k] += M[a][b] * dR[k][a][b];
  // Through the normalisation q_hat = q / |q|: d q_hat / d q = (I - q_hat q_hat^T) / |q|.
  const double dot = gqn[0] * qn[0] + gqn[1] * qn[1] + gqn[2] * qn[2] + gqn[3] * qn[3];
  for (int k = 0; k < 4; ++k) (*d_q)[k] = (gqn[k] - qn[k] * dot) / norm;
  for (int a = 0; a < 3; ++a) (*d_t)[a] = gt[a];
}

template struct RayBatch<float>;
template struct RayBatch<double>;
template struct RayGrads<float>;
template struct RayGrads<double>;
template class Renderer<float>;
template class Renderer<double>;
template void rays_from_pose<float>(const PoseParams&, const float*, const float*, const float*,
                                    int64_t, RayBatch<float>*, int64_t);
template void rays_from_pose<double>(const PoseParams&, const double*, const double*,
                                     const double*, int64_t, RayBatch<double>*, int64_t);
template void pose_backward<float>(const PoseParams&, const float*, const float*, const float*,
                                   const RayGrads<float>&, int64_t, int64_t,
                                   std::array<double, 4>*, std::array<double, 3>*);
template void pose_backward<double>(const PoseParams&, const double*, const double*,
                                    const double*, const RayGrads<double>&, int64_t, int64_t,
                                    std::array<double, 4>*, std::array<double, 3>*);

}  // namespace unislam::render
