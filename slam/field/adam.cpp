// Dense and sparse Adam (Kingma & Ba) with bias correction; see adam.h for the sparse semantics.
#include "slam/field/adam.h"

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>

#include "core/parallel.h"

namespace unislam::field {

Status AdamGroupConfig::Check() const {
  if (!(lr >= 0) || !std::isfinite(lr)) return Status::Error("lr must be finite and >= 0");
  if (!(beta1 >= 0 && beta1 < 1)) return Status::Error("beta1 must be in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) return Status::Error("beta2 must be in [0, 1)");
  if (!(eps > 0)) return Status::Error("eps must be > 0");
  return Status::Ok();
}

namespace {
template <class T>
void write_vec(std::ostream& os, const std::vector<T>& v) {
  const uint64_t n = v.size();
  os.write(reinterpret_cast<const char*>(&n), sizeof(n));
  os.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
}
template <class T>
bool read_vec(std::istream& is, std::vector<T>* v) {
  uint64_t n = 0;
  if (!is.read(reinterpret_cast<char*>(&n), sizeof(n))) return false;
  if (n != v->size()) return false;  // sizes are fixed by the field layout
  return static_cast<bool>(
      is.read(reinterpret_cast<char*>(v->data()), static_cast<std::streamsize>(n * sizeof(T))));
}
}  // namespace

template <class T>
DenseAdam<T>::DenseAdam(int64_t begin, int64_t end, const AdamGroupConfig& cfg)
    : begin_(begin), end_(end), cfg_(cfg), m_(end - begin, T(0)), v_(end - begin, T(0)) {}

template <class T>
void DenseAdam<T>::reset_state() {
  step_ = 0;
  std::fill(m_.begin(), m_.end(), T(0));
  std::fill(v_.begin(), v_.end(), T(0));
}

template <class T>
void DenseAdam<T>::step(T* params, T* grads) {
  ++step_;
  const double bc1 = 1.0 - std::pow(cfg_.beta1, static_cast<double>(step_));
  const double bc2 = 1.0 - std::pow(cfg_.beta2, static_cast<double>(step_));
  const T step_size = static_cast<T>(cfg_.lr / bc1);
  const T inv_sqrt_bc2 = static_cast<T>(1.0 / std::sqrt(bc2));
  const T b1 = static_cast<T>(cfg_.beta1), b2 = static_cast<T>(cfg_.beta2);
  const T eps = static_cast<T>(cfg_.eps);
  T* p = params + begin_;
  T* g = grads + begin_;
  for (int64_t i = 0; i < end_ - begin_; ++i) {
    m_[i] = b1 * m_[i] + (T(1) - b1) * g[i];
    v_[i] = b2 * v_[i] + (T(1) - b2) * g[i] * g[i];
    p[i] -= step_size * m_[i] / (std::sqrt(v_[i]) * inv_sqrt_bc2 + eps);
    g[i] = T(0);
  }
}

template <class T>
void DenseAdam<T>::write(std::ostream& os) const {
  os.write(reinterpret_cast<const char*>(&step_), sizeof(step_));
  write_vec(os, m_);
  write_vec(os, v_);
}

template <class T>
bool DenseAdam<T>::read(std::istream& is) {
  if (!is.read(reinterpret_cast<char*>(&step_), sizeof(step_))) return false;
  return read_vec(is, &m_) && read_vec(is, &v_);
}

template <class T>
SparseAdam<T>::SparseAdam(int64_t begin, int64_t rows, int row_size, const AdamGroupConfig& cfg)
    : begin_(begin),
      rows_(rows),
      row_size_(row_size),
      cfg_(cfg),
      mv_(2 * rows * row_size, T(0)),
      steps_(rows, 0) {}

template <class T>
void SparseAdam<T>::reset_state() {
  std::fill(mv_.begin(), mv_.end(), T(0));
  std::fill(steps_.begin(), steps_.end(), 0u);
}

template <class T>
void SparseAdam<T>::step(T* params, T* grads, TouchedRows* touched) {
  const T b1 = static_cast<T>(cfg_.beta1), b2 = static_cast<T>(cfg_.beta2);
  const T eps = static_cast<T>(cfg_.eps);
  const int rs = row_size_;
  T* p = params + begin_;
  T* g = grads + begin_;
  // Bias-correction factors by step count, computed once per count (rows share counts).
  const int levels = touched->num_levels();
  std::vector<uint32_t> level_max(levels, 0);
  parallel_for(0, levels, 1, [&](int64_t l0, int64_t l1, int64_t) {
    for (int64_t l = l0; l < l1; ++l)
      for (int64_t w = touched->level_word_begin(l); w < touched->level_word_end(l); ++w)
        for (uint64_t b = touched->bits[w]; b; b &= b - 1)
          level_max[l] = std::max(level_max[l], steps_[w * 64 + __builtin_ctzll(b)] + 1);
  });
  uint32_t max_step = 0;
  for (uint32_t m : level_max) max_step = std::max(max_step, m);
  const bool cfg_changed =
      bias_lr_cfg_lr_ != cfg_.lr || bias_b1_ != cfg_.beta1 || bias_b2_ != cfg_.beta2;
  if (bias_lr_.size() <= max_step || cfg_changed) {
    const size_t from = cfg_changed ? 1 : std::max<size_t>(bias_lr_.size(), 1);
    bias_lr_.resize(std::max<size_t>({max_step + 1, 2 * bias_lr_.size(), 2}));
    bias_v_.resize(bias_lr_.size());
    for (size_t k = from; k < bias_lr_.size(); ++k) {
      const double bc1 = 1.0 - std::pow(cfg_.beta1, static_cast<double>(k));
      const double bc2 = 1.0 - std::pow(cfg_.beta2, static_cast<double>(k));
      bias_lr_[k] = static_cast<T>(cfg_.lr / bc1);
      bias_v_[k] = static_cast<T>(1.0 / std::sqrt(bc2));
    }
    bias_lr_cfg_lr_ = cfg_.lr;
    bias_b1_ = cfg_.beta1;
    bias_b2_ = cfg_.beta2;
  }
  parallel_for(0, levels, 1, [&](int64_t l0, int64_t l1, int64_t) {
    for (int64_t l = l0; l < l1; ++l) {
      for (int64_t w = touched->level_word_begin(l); w < touched->level_word_end(l); ++w) {
        uint64_t b = touched->bits[w];
        touched->bits[w] = 0;
        for (; b; b &= b - 1) {
          const int64_t r = w * 64 + __builtin_ctzll(b);
          const uint32_t k = ++steps_[r];
          const T step_size = bias_lr_[k];
          const T inv_sqrt_bc2 = bias_v_[k];
          const int64_t base = r * rs;
          T* mv = mv_.data() + 2 * base;  // m and v of a row side by side (one cache line)
          for (int f = 0; f < rs; ++f) {
            const int64_t i = base + f;
            T& m = mv[2 * f];
            T& v = mv[2 * f + 1];
            m = b1 * m + (T(1) - b1) * g[i];
            v = b2 * v + (T(1) - b2) * g[i] * g[i];
            p[i] -= step_size * m / (std::sqrt(v) * inv_sqrt_bc2 + eps);
            g[i] = T(0);
          }
        }
      }
    }
  });
}

template <class T>
void SparseAdam<T>::write(std::ostream& os) const {
  write_vec(os, mv_);
  write_vec(os, steps_);
}

template <class T>
bool SparseAdam<T>::read(std::istream& is) {
  return read_vec(is, &mv_) && read_vec(is, &steps_);
}

template class DenseAdam<float>;
template class DenseAdam<double>;
template class SparseAdam<float>;
template class SparseAdam<double>;

}  // namespace unislam::field
