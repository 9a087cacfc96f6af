// Small fully connected decoder (paper 3.1: two hidden layers of 32, ReLU, tanh/sigmoid output)
// with batched forward and hand-derived backward; weights live in a flat buffer owned elsewhere.
// Activations are feature-major ([channel][sample]) so the inner loops run over samples (SIMD).
#pragma once

#include <cstdint>

#include "core/rng.h"
#include "core/status.h"

namespace unislam::field {

enum class Activation { kNone, kReLU, kTanh, kSigmoid };

struct MlpConfig {
  int input_dim = 32;
  int hidden_width = 32;
  int hidden_layers = 2;
  int output_dim = 1;
  Activation output_activation = Activation::kTanh;
  Status Check() const;
};

// Parameter layout per layer k (k = 0 .. hidden_layers): W_k [out][in] row-major, then b_k [out].
template <class T>
class Mlp {
 public:
  Mlp() = default;
  explicit Mlp(const MlpConfig& cfg);

  const MlpConfig& config() const { return cfg_; }
  int num_layers() const { return cfg_.hidden_layers + 1; }
  int layer_in(int k) const { return k == 0 ? cfg_.input_dim : cfg_.hidden_width; }
  int layer_out(int k) const { return k == cfg_.hidden_layers ? cfg_.output_dim : cfg_.hidden_width; }
  int64_t weight_offset(int k) const;
  int64_t bias_offset(int k) const { return weight_offset(k) + int64_t{layer_out(k)} * layer_in(k); }
  int64_t num_params() const { return weight_offset(num_layers()); }

  // PyTorch Linear default: U(-1/sqrt(in), 1/sqrt(in)) for weights and biases.
  void init_params(T* params, Rng& rng) const;

  // Elements of the forward workspace (post-activation hidden layers) and backward scratch.
  int64_t workspace_size(int64_t n) const { return int64_t{cfg_.hidden_layers} * cfg_.hidden_width * n; }
  int64_t scratch_size(int64_t n) const;

  // x [input_dim][n] -> out [output_dim][n]; work receives the hidden activations.
  void forward(const T* params, const T* x, int64_t n, T* work, T* out) const;
  // Given d loss / d out: d_x (optional, written) and d_params (optional, accumulated). Tracking
  // passes d_params = nullptr and so skips every weight-gradient product.
  void backward(const T* params, const T* x, const T* work, const T* out, const T* d_out,
                int64_t n, T* d_x, T* d_params, T* scratch) const;

 private:
  MlpConfig cfg_;
};

// Building blocks (exposed for benchmarks and tests): y[o][s] = b[o] + sum_i W(o,i) x[i][s]
// with W(o,i) = w[o * w_so + i * w_si]; dw[o*in+i] += sum_s dy[o][s] x[i][s] (and db).
template <class T>
void dense_forward(const T* w, int64_t w_so, int64_t w_si, const T* b, const T* x, int in,
                   int out, int64_t n, T* y);
template <class T>
void dense_weight_grad(const T* dy, const T* x, int in, int out, int64_t n, T* dw, T* db);

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace unislam::field
