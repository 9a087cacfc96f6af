// Dense and sparse Adam (Kingma & Ba) with bias correction; see adam.h for the sparse semantics.
#include "slam/field/adam.h"

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <type_traits>

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__BMI2__)
#include <immintrin.h>
#endif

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
  max_row_steps_ = 0;
}

template <class T>
void SparseAdam<T>::ensure_bias_tables(uint32_t max_step) {
  const bool cfg_changed =
      bias_lr_cfg_lr_ != cfg_.lr || bias_b1_ != cfg_.beta1 || bias_b2_ != cfg_.beta2;
  if (bias_lr_.size() > max_step && !cfg_changed) return;
  const size_t from = cfg_changed ? 1 : std::max<size_t>(bias_lr_.size(), 1);
  bias_lr_.resize(std::max<size_t>({size_t{max_step} + 1, bias_lr_.size(), 2}));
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

namespace {

// The update of one row (row_size values), shared by every path. The fused multiply-adds are
// written out (GCC contracts a * b + c in C++ at its own choice, which would make the scalar and
// the vector path below round differently); with them both give the same bits.
template <class T>
inline void adam_row(T* p, T* g, T* mv, int rs, T b1, T b2, T eps, T step_size, T inv_sqrt_bc2) {
  const T c1 = T(1) - b1, c2 = T(1) - b2;
  for (int f = 0; f < rs; ++f) {
    T& m = mv[2 * f];
    T& v = mv[2 * f + 1];
    const T gf = g[f];
    const T c1g = c1 * gf, c2gg = (c2 * gf) * gf;
    m = std::fma(b1, m, c1g);
    v = std::fma(b2, v, c2gg);
    const T den = std::fma(std::sqrt(v), inv_sqrt_bc2, eps);
    const T q = (step_size * m) / den;
    p[f] = p[f] - q;
    g[f] = T(0);
  }
}

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__BMI2__)
// float rows of two values, 8 rows per vector: the touched rows of a group of 8 (one byte of the
// bitset) are updated under a mask. Coarse levels and saturated tables have every row touched,
// so the scalar loop's per-row branch and lookups dominated there; the fine levels of a large
// table are sparse, and the lines of the next word's touched groups are prefetched.
struct AdamF2Vec {
  __m512 b1, c1, b2, c2, eps;
  const float* bias_lr;
  const float* bias_v;
};

inline void adam_group_f2(const AdamF2Vec& k, uint32_t mask8, float* p, float* g, float* mv,
                          uint32_t* steps) {
  // 16 lanes = 8 rows x 2 values; row r's lanes are 2r and 2r + 1.
  const __mmask16 lanes = static_cast<__mmask16>(_pdep_u32(mask8, 0x5555u) * 3u);
  const __mmask8 rows = static_cast<__mmask8>(mask8);
  static const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  static const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
  static const __m512i lo = _mm512_setr_epi32(0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23);
  static const __m512i hi = _mm512_setr_epi32(8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31);
  static const __m512i dup = _mm512_setr_epi32(0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7);
  __m256i st = _mm256_maskz_loadu_epi32(rows, steps);
  st = _mm256_mask_add_epi32(st, rows, st, _mm256_set1_epi32(1));
  _mm256_mask_storeu_epi32(steps, rows, st);
  // Untouched rows gather entry 0 (never used: their lanes are not stored).
  const __m256i kk = _mm256_maskz_mov_epi32(rows, st);
  const __m512 lr8 = _mm512_castps256_ps512(_mm256_i32gather_ps(k.bias_lr, kk, 4));
  const __m512 iv8 = _mm512_castps256_ps512(_mm256_i32gather_ps(k.bias_v, kk, 4));
  const __m512 step_size = _mm512_permutexvar_ps(dup, lr8), inv_sqrt_bc2 = _mm512_permutexvar_ps(dup, iv8);
  const __m512 gv = _mm512_loadu_ps(g), pv = _mm512_loadu_ps(p);
  const __m512 mva = _mm512_loadu_ps(mv), mvb = _mm512_loadu_ps(mv + 16);
  __m512 m = _mm512_permutex2var_ps(mva, even, mvb), v = _mm512_permutex2var_ps(mva, odd, mvb);
  m = _mm512_fmadd_ps(k.b1, m, _mm512_mul_ps(k.c1, gv));
  v = _mm512_fmadd_ps(k.b2, v, _mm512_mul_ps(_mm512_mul_ps(k.c2, gv), gv));
  const __m512 den = _mm512_fmadd_ps(_mm512_sqrt_ps(v), inv_sqrt_bc2, k.eps);
  const __m512 pn = _mm512_sub_ps(pv, _mm512_div_ps(_mm512_mul_ps(step_size, m), den));
  _mm512_mask_storeu_ps(p, lanes, pn);
  _mm512_mask_storeu_ps(g, lanes, _mm512_setzero_ps());
  _mm512_mask_storeu_ps(mv, static_cast<__mmask16>(_pdep_u32(mask8 & 0xFu, 0x1111u) * 15u),
                        _mm512_permutex2var_ps(m, lo, v));
  _mm512_mask_storeu_ps(mv + 16, static_cast<__mmask16>(_pdep_u32(mask8 >> 4, 0x1111u) * 15u),
                        _mm512_permutex2var_ps(m, hi, v));
}

inline void prefetch_word_f2(uint64_t bits, float* p, float* g, float* mv, uint32_t* steps) {
  for (int grp = 0; grp < 8; ++grp) {
    if (!((bits >> (8 * grp)) & 0xFFu)) continue;
    __builtin_prefetch(p + 16 * grp, 1, 3);
    __builtin_prefetch(g + 16 * grp, 1, 3);
    __builtin_prefetch(mv + 32 * grp, 1, 3);
    __builtin_prefetch(mv + 32 * grp + 16, 1, 3);
    __builtin_prefetch(steps + 8 * grp, 1, 3);
  }
}
#endif

}  // namespace

template <class T>
void SparseAdam<T>::step(T* params, T* grads, TouchedRows* touched) {
  const T b1 = static_cast<T>(cfg_.beta1), b2 = static_cast<T>(cfg_.beta2);
  const T eps = static_cast<T>(cfg_.eps);
  const int rs = row_size_;
  T* p = params + begin_;
  T* g = grads + begin_;
  // A row's step count grows by at most one per call, so the bias-correction tables need entries
  // up to the bound on every row's count plus one (no pass over the touched rows to find it).
  ++max_row_steps_;
  ensure_bias_tables(max_row_steps_);
  const int levels = touched->num_levels();
  parallel_for(0, levels, 1, [&](int64_t l0, int64_t l1, int64_t) {
    for (int64_t l = l0; l < l1; ++l) {
      const int64_t w0 = touched->level_word_begin(l), w1 = touched->level_word_end(l);
#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__BMI2__)
      if constexpr (std::is_same_v<T, float>) {
        if (rs == 2) {
          const AdamF2Vec k{_mm512_set1_ps(b1), _mm512_set1_ps(1.0f - b1), _mm512_set1_ps(b2),
                            _mm512_set1_ps(1.0f - b2), _mm512_set1_ps(eps), bias_lr_.data(),
                            bias_v_.data()};
          constexpr int64_t kAhead = 2;  // words
          for (int64_t w = w0; w < std::min(w0 + kAhead, w1); ++w)
            prefetch_word_f2(touched->bits[w], p + 128 * w, g + 128 * w, mv_.data() + 256 * w,
                             steps_.data() + 64 * w);
          for (int64_t w = w0; w < w1; ++w) {
            if (w + kAhead < w1) {
              const int64_t a = w + kAhead;
              prefetch_word_f2(touched->bits[a], p + 128 * a, g + 128 * a, mv_.data() + 256 * a,
                               steps_.data() + 64 * a);
            }
            const uint64_t b = touched->bits[w];
            if (!b) continue;
            touched->bits[w] = 0;
            for (int grp = 0; grp < 8; ++grp) {
              const uint32_t m8 = static_cast<uint32_t>((b >> (8 * grp)) & 0xFFu);
              if (!m8) continue;
              const int64_t r = 64 * w + 8 * grp;
              adam_group_f2(k, m8, p + 2 * r, g + 2 * r, mv_.data() + 4 * r, steps_.data() + r);
            }
          }
          continue;
        }
      }
#endif
      for (int64_t w = w0; w < w1; ++w) {
        uint64_t b = touched->bits[w];
        touched->bits[w] = 0;
        for (; b; b &= b - 1) {
          const int64_t r = w * 64 + __builtin_ctzll(b);
          const uint32_t k = ++steps_[r];
          const int64_t base = r * rs;
          // m and v of a row side by side (one cache line)
          adam_row(p + base, g + base, mv_.data() + 2 * base, rs, b1, b2, eps, bias_lr_[k], bias_v_[k]);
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
  if (!read_vec(is, &mv_) || !read_vec(is, &steps_)) return false;
  max_row_steps_ = steps_.empty() ? 0 : *std::max_element(steps_.begin(), steps_.end());
  return true;
}

template class DenseAdam<float>;
template class DenseAdam<double>;
template class SparseAdam<float>;
template class SparseAdam<double>;

}  // namespace unislam::field
