// The position encoding of one decoder (docs/field.md, "Encodings"): the multiresolution hash grid
// (the method) or the tri-plane (the model-design ablation). The kind is chosen per field by
// `field.geometry_encoding` / `field.appearance_encoding`. Every call dispatches once on the kind
// and then runs that encoding's kernel over the whole batch (never per sample), so the hash grid's
// hot loops are the same as when called directly.
#pragma once

#include <cstdint>
#include <string>

#include "core/rng.h"
#include "core/status.h"
#include "slam/field/field_options.h"
#include "slam/field/hash_grid.h"
#include "slam/field/triplane.h"

namespace unislam::field {

template <class T>
class Encoding {
 public:
  Encoding() = default;
  explicit Encoding(const HashGrid<T>& grid) : kind_(EncodingKind::kHash), hash_(grid) {}
  explicit Encoding(const TriPlane<T>& planes) : kind_(EncodingKind::kTriPlane), tri_(planes) {}

  EncodingKind kind() const { return kind_; }
  bool is_hash() const { return kind_ == EncodingKind::kHash; }
  // The encoding itself (contract: of that kind).
  const HashGrid<T>& hash() const;
  const TriPlane<T>& triplane() const;

  // Levels: the units of the level-by-level forward and of the per-level backward ownership
  // (hash: its L levels; tri-plane: its two resolutions).
  int num_levels() const { return is_hash() ? hash_.num_levels() : tri_.num_levels(); }
  int feature_dim() const { return is_hash() ? hash_.feature_dim() : tri_.feature_dim(); }
  int row_size() const { return is_hash() ? hash_.config().features_per_level : tri_.row_size(); }
  int64_t num_rows() const { return is_hash() ? hash_.num_rows() : tri_.num_rows(); }
  int64_t num_params() const { return is_hash() ? hash_.num_params() : tri_.num_params(); }

  void init_params(T* params, Rng& rng) const;
  TouchedRows make_touched() const { return is_hash() ? hash_.make_touched() : tri_.make_touched(); }

  // HashGrid's contracts (hash_grid.h), for either kind.
  void forward(const T* params, const T* px, const T* py, const T* pz, int64_t n, T* feats,
               int64_t ld, T* jac = nullptr) const {
    if (is_hash())
      hash_.forward(params, px, py, pz, n, feats, ld, jac);
    else
      tri_.forward(params, px, py, pz, n, feats, ld, jac);
  }
  void forward_levels(const T* params, const T* px, const T* py, const T* pz, int64_t n, T* feats,
                      int64_t ld, T* jac, int l0, int l1) const {
    if (is_hash())
      hash_.forward_levels(params, px, py, pz, n, feats, ld, jac, l0, l1);
    else
      tri_.forward_levels(params, px, py, pz, n, feats, ld, jac, l0, l1);
  }
  void forward_tiled(const T* params, const T* px, const T* py, const T* pz, int64_t n,
                     int64_t tile, T* feats, T* jac = nullptr) const {
    if (is_hash())
      hash_.forward_tiled(params, px, py, pz, n, tile, feats, jac);
    else
      tri_.forward_tiled(params, px, py, pz, n, tile, feats, jac);
  }
  void backward(const T* px, const T* py, const T* pz, int64_t n, const T* d_feats, int64_t ld,
                int l0, int l1, T* grad, TouchedRows* touched) const {
    if (is_hash())
      hash_.backward(px, py, pz, n, d_feats, ld, l0, l1, grad, touched);
    else
      tri_.backward(px, py, pz, n, d_feats, ld, l0, l1, grad, touched);
  }
  void spatial_backward(const T* jac, const T* d_feats, int64_t n, int64_t ld, T* d_px, T* d_py,
                        T* d_pz, bool accumulate) const {
    contract_spatial_jacobian(feature_dim(), jac, d_feats, n, ld, d_px, d_py, d_pz, accumulate);
  }

 private:
  EncodingKind kind_ = EncodingKind::kHash;
  HashGrid<T> hash_;  // empty unless kind_ is kHash
  TriPlane<T> tri_;   // empty unless kind_ is kTriPlane
};

extern template class Encoding<float>;
extern template class Encoding<double>;

}  // namespace unislam::field
