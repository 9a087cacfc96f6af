# slam/system: options and presets, and the run loop over the SLAM layers below.
unislam_add_library(unislam_system
  SOURCES options.cpp slam_system.cpp run_state.cpp
  DEPS unislam_tracking unislam_mapping unislam_mesh unislam_datasets unislam_core
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
