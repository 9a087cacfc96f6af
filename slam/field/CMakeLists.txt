# slam/field: hash grid and tri-plane encodings, MLP decoders, Adam (dense + sparse), the two-grid scene field.
unislam_add_library(unislam_field
  SOURCES hash_grid.cpp triplane.cpp encoding.cpp mlp.cpp adam.cpp scene_field.cpp
  DEPS unislam_core)
