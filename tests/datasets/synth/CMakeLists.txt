# Synthetic generator tests (fast: small images, few frames).
unislam_add_test(test_synth_scene SOURCES test_scene.cpp DEPS unislam_synth)
unislam_add_test(test_synth_path SOURCES test_path.cpp DEPS unislam_synth)
unislam_add_test(test_synth_render SOURCES test_render.cpp DEPS unislam_synth)
unislam_add_test(test_synth_sensor SOURCES test_sensor.cpp DEPS unislam_synth nlohmann_json::nlohmann_json)
unislam_add_test(test_synth_sequence SOURCES test_sequence.cpp DEPS unislam_synth nlohmann_json::nlohmann_json)
# Read-back through the dataset loaders.
unislam_add_test(test_synth_loaders SOURCES test_loaders.cpp DEPS unislam_synth unislam_datasets)
