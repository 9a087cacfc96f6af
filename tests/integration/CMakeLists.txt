# End-to-end regression on tiny synthetic sequences through the command-line tool (synth -> run
# -> eval). Thresholds and how they were set: docs/regression.md.
unislam_add_test(test_integration_regression SOURCES test_regression.cpp
                 DEPS unislam_core nlohmann_json::nlohmann_json LABELS integration TIMEOUT 1200)
target_compile_definitions(test_integration_regression PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_regression unislam)
