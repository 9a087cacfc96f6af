// The field.* config section (paper 3.1, supp. A.1).
#pragma once

#include "core/status.h"

namespace unislam::field {

// The `field.*` config section: the architecture of both grids and decoders. Its members are
// the config keys (field.levels, field.log2_table_appearance, ...); presets set the values.
struct FieldOptions {
  int levels = 16;                   // L
  int features_per_level = 2;        // F
  int base_resolution = 16;          // coarsest level resolution
  double voxel_m = 0.01;             // finest cell: finest resolution = ceil(max box side / voxel)
  int log2_table_geometry = 16;      // paper supp. A.1
  int log2_table_appearance = 16;    // 19 on Replica (the presets set it)
  int hidden_width = 32;             // decoders hidden_width -> ... -> out
  int hidden_layers = 2;
  double init_range = 1e-4;          // table entries uniform in [-init_range, init_range]
  Status Check() const;              // names the offending key
};
}  // namespace unislam::field
