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

// Colour completion for a ray whose colour was evaluated only at some samples (the others hold
// rgb = 0 in the composite): the skipped samples take the weighted mean colour of the evaluated
// ones, so C = p A / W with A = sum_eval w_i c_i and W = sum_eval w_i (docs/field.md "Samples
// that are skipped"). With every sample evaluated W = p and C = A.
template <class T>
struct ColorCompletion {
  T scale = 1;              // p / W (0 when no sample was evaluated)
  T mean[3] = {0, 0, 0};    // A / W
};

// Rescales out->rgb (= A on entry) to the completed colour; evaluated[i] != 0 marks the samples
// whose colour was evaluated.
template <class T>
ColorCompletion<T> complete_color(const T* w, const uint8_t* evaluated, int n, RayOutputs<T>* out);

// With G = d loss / d C: the caller runs composite_outputs_backward with d_out.rgb = scale * G
// (which gives the evaluated samples' d_rgb and the first d_w term), then this adds the rest of
// d loss / d w: (1 - scale) G.mean for evaluated samples and G.mean for skipped ones.
template <class T>
void complete_color_backward(const ColorCompletion<T>& cc, const uint8_t* evaluated, int n,
                             const T g_rgb[3], T* d_w);

}  // namespace unislam::render
