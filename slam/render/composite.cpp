// Compositing kernels and their backward (derivations in docs/field.md).
#include "slam/render/composite.h"

#include <cmath>

#include "core/status.h"

namespace unislam::render {

namespace {
template <class T>
inline T sigmoid(T x) {
  return T(1) / (T(1) + std::exp(-x));
}
}  // namespace

template <class T>
T composite_weights(const T* s, int n, T beta, T* w) {
  T trans = 1;  // T_i = exp(-sum_{j<i} sigma_j)
  for (int i = 0; i < n; ++i) {
    const T sigma = beta * sigmoid(-beta * s[i]);
    const T alpha = -std::expm1(-sigma);
    w[i] = trans * alpha;
    trans *= T(1) - alpha;
  }
  return T(1) - trans;
}

template <class T>
void composite_weights_backward(const T* s, const T* w, int n, T beta, const T* d_w, T* d_s,
                                T* d_beta) {
  // Suffix sums of G_i w_i run backwards; T_{j+1} is recovered forwards first.
  UNISLAM_CHECK(n <= 512, "composite: at most 512 samples per ray");
  T tn[512];
  T trans = 1;
  for (int i = 0; i < n; ++i) {
    const T sigma = beta * sigmoid(-beta * s[i]);
    trans *= std::exp(-sigma);
    tn[i] = trans;
  }
  T suffix = 0;  // sum_{i > j} G_i w_i
  T db = 0;
  for (int j = n - 1; j >= 0; --j) {
    const T d_sigma = d_w[j] * tn[j] - suffix;
    suffix += d_w[j] * w[j];
    const T sg = sigmoid(-beta * s[j]);
    const T dsg = sg * (T(1) - sg);
    d_s[j] = d_sigma * (-beta * beta * dsg);         // d sigma / d s = -beta^2 sg (1 - sg)
    db += d_sigma * (sg - beta * s[j] * dsg);        // d sigma / d beta = sg - beta s sg (1 - sg)
  }
  if (d_beta) *d_beta += db;
}

template <class T>
RayOutputs<T> composite_outputs(const T* w, const T* t, const T* rgb, int64_t rgb_stride, int n) {
  RayOutputs<T> o;
  for (int i = 0; i < n; ++i) {
    o.p += w[i];
    o.depth += w[i] * t[i];
    if (rgb)
      for (int c = 0; c < 3; ++c) o.rgb[c] += w[i] * rgb[c * rgb_stride + i];
  }
  T var = 0;
  for (int i = 0; i < n; ++i) var += w[i] * (o.depth - t[i]) * (o.depth - t[i]);
  o.depth_std = std::sqrt(var);
  o.beta_m = (T(1) - o.p) * (T(1) - o.p);
  return o;
}

template <class T>
void composite_outputs_backward(const T* w, const T* t, const T* rgb, int64_t rgb_stride, int n,
                                const RayOutputs<T>& out, const RayOutputs<T>& g, T* d_w,
                                T* d_rgb) {
  // beta_m = (1 - p)^2 feeds p; depth_std = sqrt(V), V = sum w_i (d - t_i)^2 with d = sum w t:
  // dV/dw_i = (d - t_i)^2 + t_i * dV/dd, dV/dd = 2 sum w_i (d - t_i).
  const T g_p = g.p - T(2) * (T(1) - out.p) * g.beta_m;
  T g_var = 0;
  if (g.depth_std != T(0) && out.depth_std > T(0)) g_var = g.depth_std / (T(2) * out.depth_std);
  T dv_dd = 0;
  if (g_var != T(0))
    for (int i = 0; i < n; ++i) dv_dd += T(2) * w[i] * (out.depth - t[i]);
  const T g_depth = g.depth + g_var * dv_dd;
  for (int i = 0; i < n; ++i) {
    T d = g_p + g_depth * t[i];
    if (g_var != T(0)) d += g_var * (out.depth - t[i]) * (out.depth - t[i]);
    if (rgb) {
      for (int c = 0; c < 3; ++c) {
        d += g.rgb[c] * rgb[c * rgb_stride + i];
        if (d_rgb) d_rgb[c * rgb_stride + i] = g.rgb[c] * w[i];
      }
    }
    d_w[i] = d;
  }
}

// C = p A / W. d C / d c_i = (p / W) w_i (evaluated i). d C / d w_i = (p / W)(c_i - A / W) +
// A / W for evaluated i (A and W both contain w_i, and p = sum of every w), = A / W for skipped.
template <class T>
ColorCompletion<T> complete_color(const T* w, const uint8_t* evaluated, int n, RayOutputs<T>* out) {
  ColorCompletion<T> cc;
  T W = 0;
  for (int i = 0; i < n; ++i)
    if (evaluated[i]) W += w[i];
  if (!(W > T(0))) {
    cc.scale = 0;
    for (int c = 0; c < 3; ++c) out->rgb[c] = 0;
    return cc;
  }
  cc.scale = out->p / W;
  for (int c = 0; c < 3; ++c) {
    cc.mean[c] = out->rgb[c] / W;
    out->rgb[c] *= cc.scale;
  }
  return cc;
}

template <class T>
void complete_color_backward(const ColorCompletion<T>& cc, const uint8_t* evaluated, int n,
                             const T g_rgb[3], T* d_w) {
  if (cc.scale == T(0)) return;
  const T g_mean = g_rgb[0] * cc.mean[0] + g_rgb[1] * cc.mean[1] + g_rgb[2] * cc.mean[2];
  const T g_eval = (T(1) - cc.scale) * g_mean;
  for (int i = 0; i < n; ++i) d_w[i] += evaluated[i] ? g_eval : g_mean;
}

template ColorCompletion<float> complete_color<float>(const float*, const uint8_t*, int,
                                                      RayOutputs<float>*);
template ColorCompletion<double> complete_color<double>(const double*, const uint8_t*, int,
                                                        RayOutputs<double>*);
template void complete_color_backward<float>(const ColorCompletion<float>&, const uint8_t*, int,
                                             const float[3], float*);
template void complete_color_backward<double>(const ColorCompletion<double>&, const uint8_t*, int,
                                              const double[3], double*);
template float composite_weights<float>(const float*, int, float, float*);
template double composite_weights<double>(const double*, int, double, double*);
template void composite_weights_backward<float>(const float*, const float*, int, float,
                                                const float*, float*, float*);
template void composite_weights_backward<double>(const double*, const double*, int, double,
                                                 const double*, double*, double*);
template RayOutputs<float> composite_outputs<float>(const float*, const float*, const float*,
                                                    int64_t, int);
template RayOutputs<double> composite_outputs<double>(const double*, const double*, const double*,
                                                      int64_t, int);
template void composite_outputs_backward<float>(const float*, const float*, const float*, int64_t,
                                                int, const RayOutputs<float>&,
                                                const RayOutputs<float>&, float*, float*);
template void composite_outputs_backward<double>(const double*, const double*, const double*,
                                                 int64_t, int, const RayOutputs<double>&,
                                                 const RayOutputs<double>&, double*, double*);

}  // namespace unislam::render
