// The classify and select phases of a pass (renderer_pass.h): outlier drop, the confidence masks
// CF (paper eq. 7), each sample's loss set and the sets' gradient scales; then the compact lists
// of the samples whose colour is evaluated and of those that get a backward (docs/field.md
// "Samples that are skipped").
#include "slam/render/renderer_pass.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "slam/render/loss_terms.h"

namespace unislam::render {

// ---- classify: masks, sets, normalisers ---------------------------------------------------------
template <class T>
void Renderer<T>::classify(Plan* pp, StepStats* st) {
  Plan& p = *pp;
  const RayBatch<T>& rays = *p.rays;
  const LossConfig& loss = *p.loss;
  const int64_t R = p.R;
  const int S = p.S;
  st->rays = R;
  std::vector<uint8_t> keep(R, 1);
  std::vector<T> res;
  res.reserve(R);
  for (int64_t r = 0; r < R; ++r)
    if (ray_valid_[r]) {
      res.push_back(std::abs(rays.depth[r] - ray_depth_[r]));
      st->low_weight_rays += ray_p_[r] < static_cast<T>(StepStats::kLowWeight);
    }
  T median = 0;
  if (!res.empty()) {
    auto mid = res.begin() + static_cast<int64_t>(res.size()) / 2;
    std::nth_element(res.begin(), mid, res.end());
    median = *mid;
    st->median_depth_residual = static_cast<double>(median);
  }
  if (loss.drop_depth_outliers) {
    if (!res.empty()) {
      const T limit = static_cast<T>(loss.outlier_factor) * median;
      for (int64_t r = 0; r < R; ++r)
        if (ray_valid_[r] && std::abs(rays.depth[r] - ray_depth_[r]) > limit) {
          keep[r] = 0;
          ++st->dropped_rays;
        }
    }
  }
  double unc_sum = 0;
  int64_t unc_count = 0;
  for (int64_t r = 0; r < R; ++r) {
    const bool valid = ray_valid_[r] != 0;
    const T one_minus_p = T(1) - ray_p_[r];
    const T beta_m = one_minus_p * one_minus_p;
    const bool cf = beta_m <= static_cast<T>(loss.pixel_uncertainty_threshold);
    if (valid) ++st->valid_depth_rays;
    // A ray without valid depth takes only L_rgb (its SDF and depth sets stay empty below).
    const bool takes_loss = valid || !p.tracking || loss.tracking_rays_without_depth;
    // At weight 0 a ray without depth takes no colour loss (and no backward); it still counts in
    // the image uncertainty above.
    const bool takes_rgb = valid || loss.rgb_weight_without_depth > 0;
    if (takes_loss) {
      unc_sum += beta_m;
      ++unc_count;
      if (cf) ++st->confident_rays;
    }
    const bool base_in = keep[r] && takes_loss;
    ray_rgb_in_[r] = !p.geometry_only && base_in && takes_rgb && (!loss.reweight.rgb || cf);
    ray_depth_in_[r] = valid && keep[r] && (!loss.reweight.depth || cf);
    ray_sdf_in_[r] = valid && keep[r] && (!loss.reweight.sdf || cf);
    const bool rgb_masked = base_in && takes_rgb && loss.reweight.rgb && !cf;
    const bool geometry_masked = valid && keep[r] && (loss.reweight.depth || loss.reweight.sdf) && !cf;
    st->masked_rays += rgb_masked || geometry_masked;
    ray_pose_[r] = p.pose && (!p.pose_rays || p.pose_rays[r]) ? 1 : 0;
    st->rgb_rays += ray_rgb_in_[r];
    st->depth_rays += ray_depth_in_[r];
    for (int k = 0; k < S; ++k) {
      const int64_t q = r * S + k;
      const SampleSet set = ray_sdf_in_[r] ? sample_set(rays.depth[r] - t_[q], p.tr_c, p.tau) : kNoSdf;
      set_[q] = set;
      st->center_samples += set == kCentre;
      st->tail_samples += set == kTail;
      st->fs_samples += set == kFreeSpace;
    }
  }
  st->mean_pixel_uncertainty = unc_count ? unc_sum / unc_count : 0.0;
  // Scale factors of each mean (empty sets contribute 0, never NaN).
  p.k_rgb = static_cast<T>(mean_gradient_scale(loss.weights.rgb, st->rgb_rays) / 3.0);
  p.rgb_weight_without_depth = static_cast<T>(loss.rgb_weight_without_depth);
  p.huber_rgb = static_cast<T>(loss.huber_rgb);
  p.huber_depth = static_cast<T>(loss.huber_depth);
  p.k_dep = static_cast<T>(mean_gradient_scale(loss.weights.depth, st->depth_rays));
  p.k_c = static_cast<T>(mean_gradient_scale(loss.weights.center, st->center_samples));
  p.k_t = static_cast<T>(mean_gradient_scale(loss.weights.tail, st->tail_samples));
  p.k_fs = static_cast<T>(mean_gradient_scale(loss.weights.free_space, st->fs_samples));
}

// ---- select: the samples that carry colour and the samples that carry gradient ----------------
// A sample's colour is evaluated when its ray's colour is used (an output, or the colour loss)
// and w > threshold. A step back-propagates through a sample when its ray takes a loss and the
// sample has colour, an SDF loss, or transmittance past it above the threshold (only then can
// its density move the ray's outputs: |d out / d sigma_i| <= T_{i+1} max|d loss / d w|).
template <class T>
void Renderer<T>::select(const Plan& p, StepStats* st) {
  const int S = p.S;
  const bool all = !(p.threshold > 0);
  const T thr = static_cast<T>(p.threshold);
  color_.begin.assign(p.num_tiles + 1, 0);
  bwd_.begin.assign(p.num_tiles + 1, 0);
  std::vector<double> chunk_skip(2 * p.num_chunks, 0.0);  // sum, max per chunk
  std::vector<int64_t> chunk_rays(p.num_chunks, 0);
  parallel_for(0, p.num_tiles, kTilesPerChunk, [&](int64_t tb, int64_t te, int64_t chunk) {
    for (int64_t tile = tb; tile < te; ++tile) {
      const int64_t r0 = tile * kRaysPerTile, r1 = std::min(p.R, r0 + kRaysPerTile);
      int64_t nc = 0, nb = 0;
      for (int64_t r = r0; r < r1; ++r) {
        const bool need_color = p.render || ray_rgb_in_[r];
        const bool has_loss = ray_rgb_in_[r] || ray_depth_in_[r] || ray_sdf_in_[r];
        T trans = 1, skipped = 0;
        for (int k = 0; k < S; ++k) {
          const int64_t q = r * S + k;
          const T w = w_[q];
          trans -= w;  // T_{k+1} = 1 - sum_{i <= k} w_i
          const bool color = need_color && (all || w > thr);
          const bool sdf = set_[q] == kCentre || set_[q] == kTail || set_[q] == kFreeSpace;
          const bool bwd = p.backward && has_loss && (all || color || sdf || trans > thr);
          if (need_color && !color) skipped += w;
          use_[q] = (color ? kUseColor : 0) | (bwd ? kUseBackward : 0);
          nc += color;
          nb += bwd;
        }
        if (need_color) {
          chunk_skip[2 * chunk] += static_cast<double>(skipped);
          chunk_skip[2 * chunk + 1] = std::max(chunk_skip[2 * chunk + 1], static_cast<double>(skipped));
          ++chunk_rays[chunk];
        }
      }
      color_.begin[tile + 1] = nc;
      bwd_.begin[tile + 1] = nb;
    }
  });
  for (int64_t t = 0; t < p.num_tiles; ++t) {
    color_.begin[t + 1] += color_.begin[t];
    bwd_.begin[t + 1] += bwd_.begin[t];
  }
  double skip_sum = 0, skip_max = 0;
  int64_t skip_rays = 0;
  for (int64_t c = 0; c < p.num_chunks; ++c) {
    skip_sum += chunk_skip[2 * c];
    skip_max = std::max(skip_max, chunk_skip[2 * c + 1]);
    skip_rays += chunk_rays[c];
  }
  st->samples = p.N;
  st->color_samples = color_.size();
  st->backward_samples = bwd_.size();
  st->skipped_weight_mean = skip_rays ? skip_sum / static_cast<double>(skip_rays) : 0.0;
  st->skipped_weight_max = skip_max;

  // The geometry's encodings and Jacobian stay in the batch arrays (evaluated at every sample);
  // the colour list holds its own (the appearance grid runs on the list only).
  auto size_list = [&](SampleList& l, int K, bool own_encodings) {
    const int64_t n = l.size();
    l.sample.resize(n);
    l.px.resize(n);
    l.py.resize(n);
    l.pz.resize(n);
    if (own_encodings) l.feats.resize(K * n);
    if (p.backward) l.d_feats.resize(K * n);
    if (p.pose) {
      if (own_encodings) l.jac.resize(3 * K * n);
      l.dpx.resize(n);
      l.dpy.resize(n);
      l.dpz.resize(n);
    }
  };
  size_list(color_, p.Ka, true);
  size_list(bwd_, p.Kg, false);
  auto append = [&](SampleList& l, int64_t* j, int64_t q) {
    l.sample[*j] = static_cast<uint32_t>(q);
    l.px[*j] = px_[q];
    l.py[*j] = py_[q];
    l.pz[*j] = pz_[q];
    ++*j;
  };
  parallel_for(0, p.num_tiles, kTilesPerChunk, [&](int64_t tb, int64_t te, int64_t) {
    for (int64_t tile = tb; tile < te; ++tile) {
      const int64_t r0 = tile * kRaysPerTile, r1 = std::min(p.R, r0 + kRaysPerTile);
      int64_t jc = color_.begin[tile], jb = bwd_.begin[tile];
      for (int64_t q = r0 * S; q < r1 * S; ++q) {
        if (use_[q] & kUseColor) append(color_, &jc, q);
        if (use_[q] & kUseBackward) append(bwd_, &jb, q);
      }
    }
  });
}

template void Renderer<float>::classify(Plan*, StepStats*);
template void Renderer<float>::select(const Plan&, StepStats*);
template void Renderer<double>::classify(Plan*, StepStats*);
template void Renderer<double>::select(const Plan&, StepStats*);

}  // namespace unislam::render
