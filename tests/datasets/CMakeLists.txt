# Dataset loader tests: fixtures are generated into temp folders by each test.
unislam_add_test(test_datasets_loaders
  SOURCES test_replica.cpp test_tum.cpp test_scannet.cpp test_errors.cpp test_prefetch.cpp test_own_data.cpp
  DEPS unislam_datasets)
# Runs the built command-line tool on fixtures (only when the app target exists).
unislam_add_test(test_datasets_cli SOURCES test_cli.cpp DEPS unislam_core nlohmann_json::nlohmann_json)
target_compile_definitions(test_datasets_cli PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_datasets_cli unislam)
