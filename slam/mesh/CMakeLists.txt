# slam/mesh: marching cubes over the field (near-surface blocks only), limited to observed space.
unislam_add_library(unislam_mesh SOURCES marching_cubes.cpp observed_space.cpp DEPS unislam_core)
