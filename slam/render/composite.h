// Volume compositing of one ray (paper eq. 2-3, 5-7): SDF s_i (truncation units) -> density
// sigma_i = beta Sigmoid(-beta s_i) -> alpha_i = 1 - exp(-sigma_i) -> w_i = T_i alpha_i; the
// ray's colour, depth, termination probability p, pixel uncertainty beta_m = (1 - p)^2 and
// depth standard deviation; and the hand-derived backward of each (docs/field.md).
#pragma once

#include <cstdint>

namespace unislam::render {

// Weights w[S] of samples sorted along the ray. Returns p = sum w = 1 - exp(-sum sigma).
template <class T>
T composite_weights(const T* s, int n, T beta, T* w);

// d loss / d s_i and d loss / d beta (accumulated) from G_i = d loss / d w_i:
// d L / d sigma_j = G_j T_{j+1} - sum_{i > j} G_i w_i.
template <class T>
void composite_weights_backward(const T* s, const T* w, int n, T beta, const T* d_w, T* d_s,
                                T* d_beta);

template <class T>
struct RayOutputs {
  T rgb[3] = {0, 0, 0};
  T depth = 0;      // sum w_i t_i
  T p = 0;          // termination probability
  T beta_m = 0;     // (1 - p)^2
  T depth_std = 0;  // sqrt(sum w_i (depth - t_i)^2)
};

// Outputs from weights, sample parameters t and sample colours rgb[c * rgb_stride + i].
template <class T>
RayOutputs<T> composite_outputs(const T* w, const T* t, const T* rgb, int64_t rgb_stride, int n);

// d loss / d w_i (written) and d loss / d rgb (written, same layout) from the gradient of every
// output (d_out fields are d loss / d output). rgb may be nullptr (then d_rgb is ignored).
template <class T>
void composite_outputs_backward(const T* w, const T* t, const T* rgb, int64_t rgb_stride, int n,
                                const RayOutputs<T>& out, const RayOutputs<T>& d_out, T* d_w,
                                T* d_rgb);

}  // namespace unislam::render
