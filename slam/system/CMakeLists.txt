# slam/system: options and presets, the run statistics' codec, and the run loop once the SLAM
# layers below are built.
unislam_add_library(unislam_system SOURCES options.cpp DEPS unislam_core PRIVATE_DEPS yaml-cpp)
set_source_files_properties(options.cpp PROPERTIES COMPILE_OPTIONS "-Wno-dangling-pointer")
# stats.json as types with one JSON codec (run_stats.h), on core alone: the run writes it,
# reports reads it.
unislam_add_library(unislam_run_stats SOURCES run_stats.cpp json_reader.cpp
                    DEPS unislam_core nlohmann_json::nlohmann_json)
if(TARGET unislam_tracking AND TARGET unislam_mapping AND TARGET unislam_mesh AND TARGET unislam_datasets)
  target_sources(unislam_system PRIVATE slam_system.cpp run_state.cpp checkpoint.cpp run_outputs.cpp)
  target_link_libraries(unislam_system PUBLIC unislam_tracking unislam_mapping unislam_mesh unislam_datasets
                        unislam_run_stats)
endif()
