# slam/mapping: keyframe database, co-visibility and strategic BA windows (paper 3.4).
unislam_add_library(unislam_mapping SOURCES keyframe_database.cpp covisibility.cpp DEPS unislam_core)
