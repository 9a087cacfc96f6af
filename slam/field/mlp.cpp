// MLP kernels: register-blocked dense layers over sample blocks of 16 (one AVX-512 vector of
// floats), written so that the compiler vectorises them without relaxed floating point.
#include "slam/field/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "core/status.h"

namespace unislam::field {

Status MlpConfig::Check() const {
  if (input_dim < 1 || hidden_width < 1 || output_dim < 1) return Status::Error("MLP dimensions must be >= 1");
  if (hidden_layers < 0 || hidden_layers > 8) return Status::Error("hidden_layers must be in [0, 8]");
  return Status::Ok();
}

template <class T>
Mlp<T>::Mlp(const MlpConfig& cfg) : cfg_(cfg) {
  const Status s = cfg.Check();
  UNISLAM_CHECK(s.ok(), "MlpConfig: " + s.message());
}

template <class T>
int64_t Mlp<T>::weight_offset(int k) const {
  int64_t off = 0;
  for (int j = 0; j < k; ++j) off += int64_t{layer_out(j)} * layer_in(j) + layer_out(j);
  return off;
}

template <class T>
int64_t Mlp<T>::scratch_size(int64_t n) const {
  const int widest = std::max({cfg_.input_dim, cfg_.hidden_width, cfg_.output_dim});
  return 2 * int64_t{widest} * n;
}

template <class T>
void Mlp<T>::init_params(T* params, Rng& rng) const {
  for (int k = 0; k < num_layers(); ++k) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(layer_in(k)));
    const int64_t count = int64_t{layer_out(k)} * layer_in(k) + layer_out(k);
    T* p = params + weight_offset(k);
    for (int64_t i = 0; i < count; ++i) p[i] = static_cast<T>(rng.uniform(-bound, bound));
  }
}

namespace {
// One 64-byte SIMD vector of T (GCC vector extension): 16 floats or 8 doubles. Unaligned loads
// and stores go through memcpy, which compiles to single vector moves.
template <class T>
struct Simd {
  typedef T V __attribute__((vector_size(64)));
  static constexpr int kLanes = 64 / sizeof(T);
  static V load(const T* p) {
    V v;
    std::memcpy(&v, p, sizeof(V));
    return v;
  }
  static void store(T* p, V v) { std::memcpy(p, &v, sizeof(V)); }
  static V splat(T x) { return V{} + x; }
  static T sum(V v) {
    T s = 0;
    for (int k = 0; k < kLanes; ++k) s += v[k];
    return s;
  }
};

// OB outputs x 2 vectors of samples in registers; the weight is a broadcast per (output, input).
template <class T, int OB>
inline void dense_block(const T* w, int64_t w_so, int64_t w_si, const T* b, const T* x, int in,
                        int o0, int64_t n, int64_t s0, T* y) {
  using S = Simd<T>;
  using V = typename S::V;
  constexpr int VL = S::kLanes;
  V acc0[OB], acc1[OB];
  for (int oo = 0; oo < OB; ++oo) acc0[oo] = acc1[oo] = S::splat(b ? b[o0 + oo] : T(0));
  for (int i = 0; i < in; ++i) {
    const V x0 = S::load(x + i * n + s0), x1 = S::load(x + i * n + s0 + VL);
    for (int oo = 0; oo < OB; ++oo) {
      const T wv = w[(o0 + oo) * w_so + i * w_si];
      acc0[oo] += wv * x0;
      acc1[oo] += wv * x1;
    }
  }
  for (int oo = 0; oo < OB; ++oo) {
    S::store(y + (o0 + oo) * n + s0, acc0[oo]);
    S::store(y + (o0 + oo) * n + s0 + VL, acc1[oo]);
  }
}

template <class T>
constexpr int block_samples() {
  return 2 * Simd<T>::kLanes;
}
}  // namespace

// The last n % block samples of a call (compact sample lists have any length) are copied into a
// zero-padded block and run through the same vector code: a scalar loop over them cost up to 16
// times a vector sample each (one dependent multiply-add chain per output), about a quarter of
// a decoder call on a list of ~600 samples. Dimensions above this bound keep the scalar tail.
constexpr int kMaxPaddedDim = 128;

template <class T>
void dense_forward(const T* w, int64_t w_so, int64_t w_si, const T* b, const T* x, int in,
                   int out, int64_t n, T* y) {
  constexpr int NB = block_samples<T>();
  const int64_t full = n - n % NB;
  auto blocks = [&](const T* xs, int64_t ns, int64_t s0, T* ys) {
    int o0 = 0;
    for (; o0 + 8 <= out; o0 += 8) dense_block<T, 8>(w, w_so, w_si, b, xs, in, o0, ns, s0, ys);
    for (; o0 + 3 <= out; o0 += 3) dense_block<T, 3>(w, w_so, w_si, b, xs, in, o0, ns, s0, ys);
    for (; o0 < out; ++o0) dense_block<T, 1>(w, w_so, w_si, b, xs, in, o0, ns, s0, ys);
  };
  for (int64_t s0 = 0; s0 < full; s0 += NB) blocks(x, n, s0, y);
  const int64_t rem = n - full;
  if (rem == 0) return;
  if (in <= kMaxPaddedDim && out <= kMaxPaddedDim) {
    alignas(64) T xt[kMaxPaddedDim * NB];
    alignas(64) T yt[kMaxPaddedDim * NB];
    for (int i = 0; i < in; ++i) {
      std::memcpy(xt + i * NB, x + i * n + full, static_cast<size_t>(rem) * sizeof(T));
      std::fill(xt + i * NB + rem, xt + (i + 1) * NB, T(0));
    }
    blocks(xt, NB, 0, yt);
    for (int o = 0; o < out; ++o)
      std::memcpy(y + o * n + full, yt + o * NB, static_cast<size_t>(rem) * sizeof(T));
    return;
  }
  for (int64_t s = full; s < n; ++s) {
    for (int o = 0; o < out; ++o) {
      T acc = b ? b[o] : T(0);
      for (int i = 0; i < in; ++i) acc += w[o * w_so + i * w_si] * x[i * n + s];
      y[o * n + s] = acc;
    }
  }
}

template <class T>
void dense_weight_grad(const T* dy, const T* x, int in, int out, int64_t n, T* dw, T* db) {
  using S = Simd<T>;
  using V = typename S::V;
  constexpr int VL = S::kLanes;
  const int64_t full = n - n % VL, rem = n - full;
  // The tail as one zero-padded vector per row (zeros add nothing to the sums).
  const bool padded = rem > 0 && in <= kMaxPaddedDim && out <= kMaxPaddedDim;
  alignas(64) T dyt[kMaxPaddedDim * VL];
  alignas(64) T xt[kMaxPaddedDim * VL];
  if (padded) {
    for (int o = 0; o < out; ++o) {
      std::memcpy(dyt + o * VL, dy + o * n + full, static_cast<size_t>(rem) * sizeof(T));
      std::fill(dyt + o * VL + rem, dyt + (o + 1) * VL, T(0));
    }
    for (int i = 0; i < in; ++i) {
      std::memcpy(xt + i * VL, x + i * n + full, static_cast<size_t>(rem) * sizeof(T));
      std::fill(xt + i * VL + rem, xt + (i + 1) * VL, T(0));
    }
  }
  const int64_t scalar_from = padded ? n : full;  // where a scalar tail starts (n: none)
  if (db) {
    for (int o = 0; o < out; ++o) {
      V acc = S::splat(T(0));
      for (int64_t s0 = 0; s0 < full; s0 += VL) acc += S::load(dy + o * n + s0);
      if (padded) acc += S::load(dyt + o * VL);
      T sum = S::sum(acc);
      for (int64_t s = scalar_from; s < n; ++s) sum += dy[o * n + s];
      db[o] += sum;
    }
  }
  // 4 outputs x 4 inputs of accumulators: 8 loads per 16 vector FMAs.
  int o0 = 0;
  for (; o0 + 4 <= out; o0 += 4) {
    int i0 = 0;
    for (; i0 + 4 <= in; i0 += 4) {
      V acc[4][4];
      for (int a = 0; a < 4; ++a)
        for (int c = 0; c < 4; ++c) acc[a][c] = S::splat(T(0));
      auto step = [&](const T* dys, const T* xs, int64_t ns, int64_t s0) {
        V d[4], xv[4];
        for (int a = 0; a < 4; ++a) d[a] = S::load(dys + (o0 + a) * ns + s0);
        for (int c = 0; c < 4; ++c) xv[c] = S::load(xs + (i0 + c) * ns + s0);
        for (int a = 0; a < 4; ++a)
          for (int c = 0; c < 4; ++c) acc[a][c] += d[a] * xv[c];
      };
      for (int64_t s0 = 0; s0 < full; s0 += VL) step(dy, x, n, s0);
      if (padded) step(dyt, xt, VL, 0);
      for (int a = 0; a < 4; ++a)
        for (int c = 0; c < 4; ++c) {
          T sum = S::sum(acc[a][c]);
          for (int64_t s = scalar_from; s < n; ++s) sum += dy[(o0 + a) * n + s] * x[(i0 + c) * n + s];
          dw[(o0 + a) * in + i0 + c] += sum;
        }
    }
    for (; i0 < in; ++i0)
      for (int a = 0; a < 4; ++a) {
        T sum = 0;
        for (int64_t s = 0; s < n; ++s) sum += dy[(o0 + a) * n + s] * x[i0 * n + s];
        dw[(o0 + a) * in + i0] += sum;
      }
  }
  for (; o0 < out; ++o0) {
    int i0 = 0;
    for (; i0 + 4 <= in; i0 += 4) {
      V acc[4] = {S::splat(T(0)), S::splat(T(0)), S::splat(T(0)), S::splat(T(0))};
      auto step = [&](const T* dys, const T* xs, int64_t ns, int64_t s0) {
        const V d = S::load(dys + o0 * ns + s0);
        for (int c = 0; c < 4; ++c) acc[c] += d * S::load(xs + (i0 + c) * ns + s0);
      };
      for (int64_t s0 = 0; s0 < full; s0 += VL) step(dy, x, n, s0);
      if (padded) step(dyt, xt, VL, 0);
      for (int c = 0; c < 4; ++c) {
        T sum = S::sum(acc[c]);
        for (int64_t s = scalar_from; s < n; ++s) sum += dy[o0 * n + s] * x[(i0 + c) * n + s];
        dw[o0 * in + i0 + c] += sum;
      }
    }
    for (; i0 < in; ++i0) {
      T sum = 0;
      for (int64_t s = 0; s < n; ++s) sum += dy[o0 * n + s] * x[i0 * n + s];
      dw[o0 * in + i0] += sum;
    }
  }
}

namespace {
template <class T>
void apply_activation(Activation act, T* y, int64_t count) {
  switch (act) {
    case Activation::kNone:
      break;
    case Activation::kReLU:
      for (int64_t i = 0; i < count; ++i) y[i] = y[i] > T(0) ? y[i] : T(0);
      break;
    case Activation::kTanh:
      for (int64_t i = 0; i < count; ++i) y[i] = std::tanh(y[i]);
      break;
    case Activation::kSigmoid:
      for (int64_t i = 0; i < count; ++i) y[i] = T(1) / (T(1) + std::exp(-y[i]));
      break;
  }
}

// d pre-activation from d post-activation, using the post-activation value a.
template <class T>
void activation_backward(Activation act, const T* a, const T* d_a, T* d_z, int64_t count) {
  switch (act) {
    case Activation::kNone:
      for (int64_t i = 0; i < count; ++i) d_z[i] = d_a[i];
      break;
    case Activation::kReLU:
      for (int64_t i = 0; i < count; ++i) d_z[i] = a[i] > T(0) ? d_a[i] : T(0);
      break;
    case Activation::kTanh:
      for (int64_t i = 0; i < count; ++i) d_z[i] = d_a[i] * (T(1) - a[i] * a[i]);
      break;
    case Activation::kSigmoid:
      for (int64_t i = 0; i < count; ++i) d_z[i] = d_a[i] * a[i] * (T(1) - a[i]);
      break;
  }
}
}  // namespace

template <class T>
void Mlp<T>::forward(const T* params, const T* x, int64_t n, T* work, T* out) const {
  const T* in = x;
  for (int k = 0; k < num_layers(); ++k) {
    const int ni = layer_in(k), no = layer_out(k);
    const bool last = k == cfg_.hidden_layers;
    T* y = last ? out : work + int64_t{k} * cfg_.hidden_width * n;
    dense_forward(params + weight_offset(k), ni, 1, params + bias_offset(k), in, ni, no, n, y);
    apply_activation(last ? cfg_.output_activation : Activation::kReLU, y, int64_t{no} * n);
    in = y;
  }
}

template <class T>
void Mlp<T>::backward(const T* params, const T* x, const T* work, const T* out, const T* d_out,
                      int64_t n, T* d_x, T* d_params, T* scratch) const {
  const int widest = std::max({cfg_.input_dim, cfg_.hidden_width, cfg_.output_dim});
  T* delta = scratch;                      // d loss / d pre-activation of layer k
  T* other = scratch + int64_t{widest} * n;  // ping-pong buffer
  activation_backward(cfg_.output_activation, out, d_out, delta, int64_t{cfg_.output_dim} * n);
  for (int k = cfg_.hidden_layers; k >= 0; --k) {
    const int ni = layer_in(k), no = layer_out(k);
    const T* input = k == 0 ? x : work + int64_t{k - 1} * cfg_.hidden_width * n;
    if (d_params)
      dense_weight_grad(delta, input, ni, no, n, d_params + weight_offset(k),
                        d_params + bias_offset(k));
    if (k == 0 && !d_x) break;
    // d input = W^T delta: the transpose is the same kernel with swapped strides.
    T* d_input = k == 0 ? d_x : other;
    dense_forward<T>(params + weight_offset(k), 1, ni, nullptr, delta, no, ni, n, d_input);
    if (k > 0) {
      activation_backward(Activation::kReLU, input, d_input, d_input, int64_t{ni} * n);
      std::swap(delta, other);
    }
  }
}

template void dense_forward<float>(const float*, int64_t, int64_t, const float*, const float*,
                                   int, int, int64_t, float*);
template void dense_forward<double>(const double*, int64_t, int64_t, const double*,
                                    const double*, int, int, int64_t, double*);
template void dense_weight_grad<float>(const float*, const float*, int, int, int64_t, float*,
                                       float*);
template void dense_weight_grad<double>(const double*, const double*, int, int, int64_t, double*,
                                        double*);
template class Mlp<float>;
template class Mlp<double>;

}  // namespace unislam::field
