// Encoding kind names and the kind-checked accessors.
#include "slam/field/encoding.h"

namespace unislam::field {

const char* to_string(EncodingKind k) { return k == EncodingKind::kTriPlane ? "triplane" : "hash"; }

Result<EncodingKind> parse_encoding_kind(const std::string& name, const std::string& key) {
  if (name == "hash") return EncodingKind::kHash;
  if (name == "triplane") return EncodingKind::kTriPlane;
  return Status::Error("option '" + key + "' must be hash or triplane; got '" + name + "'");
}

template <class T>
const HashGrid<T>& Encoding<T>::hash() const {
  UNISLAM_CHECK(is_hash(), "Encoding::hash: the encoding is a tri-plane");
  return hash_;
}

template <class T>
const TriPlane<T>& Encoding<T>::triplane() const {
  UNISLAM_CHECK(!is_hash(), "Encoding::triplane: the encoding is a hash grid");
  return tri_;
}

template <class T>
void Encoding<T>::init_params(T* params, Rng& rng) const {
  if (is_hash())
    hash_.init_params(params, rng);
  else
    tri_.init_params(params, rng);
}

template class Encoding<float>;
template class Encoding<double>;

}  // namespace unislam::field
