// The field.* config section (paper 3.1, supp. A.1).
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"

namespace unislam::field {

// The position encoding of a decoder (docs/field.md, "Encodings").
enum class EncodingKind : uint8_t { kHash = 0, kTriPlane = 1 };
const char* to_string(EncodingKind k);  // hash | triplane
// `key` names the option in the error (field.geometry_encoding, ...).
Result<EncodingKind> parse_encoding_kind(const std::string& name, const std::string& key);

// The `field.*` section: the architecture of both encodings and decoders. Its members are
// the config keys (field.levels, field.log2_table_appearance, ...); presets set the values.
struct FieldOptions {
  // Encoding of each decoder: hash (the method) or triplane (the model-design ablation).
  EncodingKind geometry_encoding = EncodingKind::kHash;
  EncodingKind appearance_encoding = EncodingKind::kHash;
  // false: one encoding (the geometry one) feeds both decoders; there is no appearance encoding.
  bool decoupled = true;
  // Hash grids.
  int levels = 16;                   // L
  int features_per_level = 2;        // F
  int base_resolution = 16;          // coarsest level resolution
  double voxel_m = 0.01;             // finest cell: finest resolution = ceil(max box side / voxel)
  int log2_table_geometry = 16;      // paper supp. A.1
  int log2_table_appearance = 16;    // 19 on Replica (the presets set it)
  // Tri-planes (ESLAM's 24 / 6 cm planes; 16 channels x 2 resolutions = 32 decoder inputs, as the
  // hash grid's 16 levels x 2 features).
  int triplane_channels = 16;
  double triplane_coarse_m = 0.24;
  double triplane_fine_m = 0.06;
  // Decoders.
  int hidden_width = 32;             // decoders hidden_width -> ... -> out
  int hidden_layers = 2;
  double init_range = 1e-4;          // encoding entries uniform in [-init_range, init_range]
  Status Check() const;              // names the offending key
};
}  // namespace unislam::field
