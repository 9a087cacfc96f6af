# The matrix library: the spec's parser and its errors, cells, the resolved spec, overrides, the
# planned folder and its markers, the Slurm script; and `unislam matrix` on bad input (exit 1,
# the message) and its --json results.
unislam_add_test(test_matrix_spec SOURCES test_spec.cpp DEPS unislam_matrix unislam_core nlohmann_json::nlohmann_json)
target_compile_definitions(test_matrix_spec PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_matrix_spec unislam)
