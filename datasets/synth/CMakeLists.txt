# unislam_synth: procedural scenes, camera loops, exact RGB-D rendering, degradations, writers.
unislam_add_library(unislam_synth
  SOURCES texture.cpp mesh_builder.cpp scene.cpp path.cpp render.cpp sensor.cpp sequence.cpp summary.cpp
  DEPS unislam_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
