// The fused render -> loss -> backward pipeline over tiles of rays (docs/performance.md levers:
// level-by-level encoding, no table scatter or weight products when the map is frozen,
// per-level ownership of table gradients, and no work on samples that cannot change a loss or a
// gradient). One pass (Renderer::run) is a fixed sequence of phases; the RenderMode decides
// what each computes. R rays of S samples, tiles of kRaysPerTile rays, chunks of tiles. This
// file holds the pass and the public API; each phase is in its own file (renderer_pass.h says
// which), the loss terms in loss_terms.h.
//
//  sample      per tile: ray parameters t (two-pass for invalid depth), normalised positions.
//  geometry    per thread block: geometry grid level by level, SDF decoder, weights w, p, depth.
//  classify    serial: outlier drop, confidence masks CF, each sample's SDF set, set sizes.
//  select      per tile: the samples whose colour is needed and those that need a backward,
//              as compact lists (docs/field.md "Samples that are skipped").
//  appearance  per thread block: appearance grid level by level on the colour list only.
//  losses      per tile: colour decoder, compositing, losses; in steps the backward through
//              compositing and both decoders on the compact lists (weight gradients per chunk).
//  tables      per (encoding, level): scatter the feature gradients into the table gradient
//              (one task per level scatters both lists when the encoding is shared).
//  rays        per tile with a ray whose pose moves: the encodings' spatial Jacobians (geometry
//              at every sample, appearance on the colour list only) contracted with d loss /
//              d encodings, summed into d loss / d origin and direction of those rays.
//  Per-chunk buffers are reduced in chunk order: deterministic for any thread count.
#include "slam/render/renderer.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "slam/render/renderer_pass.h"

namespace unislam::render {

using field::SceneField;

template <class T>
void RayBatch<T>::resize(int64_t n) {
  for (auto* v : {&ox, &oy, &oz, &dx, &dy, &dz, &r, &g, &b, &depth}) v->resize(n);
}

template <class T>
void RayGrads<T>::resize(int64_t n) {
  for (auto* v : {&d_ox, &d_oy, &d_oz, &d_dx, &d_dy, &d_dz}) v->assign(n, T(0));
}

template <class T>
Renderer<T>::Renderer(const RenderOptions& cfg) : cfg_(cfg) {
  const Status s = cfg.Check();
  UNISLAM_CHECK(s.ok(), "RenderOptions: " + s.message());
}

template <class T>
StepStats Renderer<T>::run(RenderMode mode, const SceneField<T>& field, SceneField<T>* grads_field,
                           const RayBatch<T>& rays, const LossConfig& loss, uint64_t seed,
                           RayGrads<T>* ray_grads, const uint8_t* pose_rays) {
  const Status ls = loss.Check();
  UNISLAM_CHECK(ls.ok(), "LossConfig: " + ls.message());
  Plan p;
  p.tracking = mode == RenderMode::kTrackingLoss || mode == RenderMode::kTrackingStep;
  p.backward = mode == RenderMode::kTrackingStep || mode == RenderMode::kMappingStep;
  p.params = mode == RenderMode::kMappingStep && grads_field != nullptr;
  p.pose = p.backward && ray_grads != nullptr;
  p.jitter = mode != RenderMode::kRender && mode != RenderMode::kRenderGeometry;
  p.render = mode == RenderMode::kRender || mode == RenderMode::kRenderJittered;
  p.geometry_only = mode == RenderMode::kRenderGeometry;
  p.field = &field;
  p.grads_field = grads_field;
  p.rays = &rays;
  p.loss = &loss;
  p.seed = seed;
  p.ray_grads = ray_grads;
  p.pose_rays = pose_rays;
  p.R = rays.size();
  p.S = cfg_.samples_per_ray();
  p.N = p.R * p.S;
  p.num_tiles = (p.R + kRaysPerTile - 1) / kRaysPerTile;
  p.num_chunks = parallel_chunk_count(0, p.num_tiles, kTilesPerChunk);
  // Large contiguous blocks of tiles (one per thread) for the level-by-level encodings, so each
  // level's table stays cache resident while the block streams through it.
  p.block_tiles = std::max<int64_t>(1, (p.num_tiles + num_threads() - 1) / num_threads());
  p.tile_len = kRaysPerTile * p.S;
  p.Kg = field.geometry_grid().feature_dim();
  p.Ka = field.appearance_grid().feature_dim();
  p.Hg = field.geometry_mlp().workspace_size(1);
  p.Ha = field.appearance_mlp().workspace_size(1);
  const auto& fc = field.config();
  for (int a = 0; a < 3; ++a) {
    p.box_lo[a] = fc.bounds_min_m[a];
    p.box_hi[a] = fc.bounds_max_m[a];
  }
  p.inv_ext = field.inv_extent();
  p.beta = field.beta();
  p.tau = field.tau();
  p.tr_c = static_cast<T>(loss.center_frac) * p.tau;
  p.threshold = cfg_.weight_threshold;

  const int64_t R = p.R, N = p.N;
  t_.resize(N);
  px_.resize(N);
  py_.resize(N);
  pz_.resize(N);
  feats_g_.resize(p.Kg * N);
  if (p.pose) jac_g_.resize(3 * p.Kg * N);
  hidden_g_.resize(p.Hg * N);
  sdf_.resize(N);
  w_.resize(N);
  set_.resize(N);
  use_.resize(N);
  ray_p_.resize(R);
  ray_depth_.resize(R);
  ray_rgb_.resize(3 * R);
  ray_valid_.resize(R);
  ray_rgb_in_.resize(R);
  ray_depth_in_.resize(R);
  ray_sdf_in_.resize(R);
  ray_pose_.resize(R);
  if (ray_grads) ray_grads->resize(R);

  StepStats st;
  sample(p);
  geometry(p);
  classify(&p, &st);
  select(p, &st);
  appearance(p);
  losses_and_backward(p, &st);
  if (p.params) table_backward(p);
  if (p.pose) ray_backward(p);
  return st;
}

template <class T>
StepStats Renderer<T>::tracking_step(const SceneField<T>& field, const RayBatch<T>& rays,
                                     const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads) {
  return run(RenderMode::kTrackingStep, field, nullptr, rays, loss, seed, ray_grads, nullptr);
}

template <class T>
StepStats Renderer<T>::mapping_step(SceneField<T>* field, const RayBatch<T>& rays,
                                    const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads,
                                    const uint8_t* pose_rays) {
  return run(RenderMode::kMappingStep, *field, field, rays, loss, seed, ray_grads, pose_rays);
}

template <class T>
StepStats Renderer<T>::evaluate_loss(const SceneField<T>& field, const RayBatch<T>& rays,
                                     const LossConfig& loss, uint64_t seed, bool tracking) {
  return run(tracking ? RenderMode::kTrackingLoss : RenderMode::kMappingLoss, field, nullptr, rays,
             loss, seed, nullptr, nullptr);
}

template <class T>
void Renderer<T>::render_geometry(const SceneField<T>& field, const RayBatch<T>& rays, RayRenders<T>* out) {
  LossConfig lc;
  run(RenderMode::kRenderGeometry, field, nullptr, rays, lc, 0, nullptr, nullptr);
  collect_renders(rays.size(), out);
}

template <class T>
void Renderer<T>::render_rays(const SceneField<T>& field, const RayBatch<T>& rays,
                              RayRenders<T>* out, const uint64_t* jitter_seed) {
  LossConfig lc;
  run(jitter_seed ? RenderMode::kRenderJittered : RenderMode::kRender, field, nullptr, rays, lc,
      jitter_seed ? *jitter_seed : 0, nullptr, nullptr);
  collect_renders(rays.size(), out);
}

template <class T>
void Renderer<T>::collect_renders(int64_t R, RayRenders<T>* out) const {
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

template struct RayBatch<float>;
template struct RayBatch<double>;
template struct RayGrads<float>;
template struct RayGrads<double>;
template class Renderer<float>;
template class Renderer<double>;

}  // namespace unislam::render
