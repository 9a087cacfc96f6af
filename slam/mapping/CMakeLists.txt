# slam/mapping: keyframe database, co-visibility and strategic BA windows (paper 3.4), and the
# mapper (field + pose optimisation) once the renderer is built.
unislam_add_library(unislam_mapping SOURCES keyframe_database.cpp covisibility.cpp schedule.cpp DEPS unislam_core)
if(TARGET unislam_tracking)
  target_sources(unislam_mapping PRIVATE mapper.cpp)
  target_link_libraries(unislam_mapping PUBLIC unislam_tracking)
endif()
