# slam/field: hash grid encoding, MLP decoders, Adam (dense + sparse), the two-grid scene field.
unislam_add_library(unislam_field
  SOURCES hash_grid.cpp mlp.cpp adam.cpp scene_field.cpp
  DEPS unislam_core)
