# slam/system: options and presets (the run loop lands with the SLAM system issue).
unislam_add_library(unislam_system SOURCES options.cpp DEPS unislam_core PRIVATE_DEPS yaml-cpp)
set_source_files_properties(options.cpp PROPERTIES COMPILE_OPTIONS "-Wno-dangling-pointer")
