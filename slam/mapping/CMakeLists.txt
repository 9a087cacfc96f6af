# slam/mapping: the mapping options, keyframe database, co-visibility and strategic BA windows
# and schedule (paper 3.4), and the mapper (field + pose optimisation).
unislam_add_library(unislam_mapping
  SOURCES mapping_options.cpp keyframe_database.cpp covisibility.cpp schedule.cpp mapper.cpp moving_mask.cpp
  DEPS unislam_tracking unislam_core)
