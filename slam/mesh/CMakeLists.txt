# slam/mesh: marching cubes over the field (near-surface blocks only).
unislam_add_library(unislam_mesh SOURCES marching_cubes.cpp DEPS unislam_core)
