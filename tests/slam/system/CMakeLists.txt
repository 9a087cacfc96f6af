unislam_add_test(test_system_options SOURCES test_options.cpp DEPS unislam_system)
unislam_add_test(test_system_run_stats SOURCES test_run_stats.cpp DEPS unislam_run_stats)
unislam_add_test(test_system_checkpoint SOURCES test_checkpoint.cpp DEPS unislam_system)
unislam_add_test(test_system_run SOURCES test_run.cpp DEPS unislam_system unislam_synth LABELS integration
                 TIMEOUT 900)
unislam_add_test(test_system_stats_report SOURCES test_stats_report.cpp
                 DEPS unislam_system unislam_synth unislam_reports LABELS integration TIMEOUT 600)
unislam_add_test(test_system_configs SOURCES test_configs.cpp DEPS unislam_system)
unislam_add_test(test_system_threads SOURCES test_threads.cpp DEPS unislam_system unislam_synth)
unislam_add_test(test_system_strategy SOURCES test_strategy.cpp DEPS unislam_system LABELS integration TIMEOUT 600)
# The run directory's rules and `unislam demo`'s argument checks, through the built tool.
unislam_add_test(test_system_run_dir SOURCES test_run_dir.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_system_run_dir PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>"
                           UNISLAM_TEST_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
add_dependencies(test_system_run_dir unislam)
# tracking.use_ground_truth and system.render_final, through the built tool.
unislam_add_test(test_system_eval_modes SOURCES test_eval_modes.cpp)
target_compile_definitions(test_system_eval_modes PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_system_eval_modes unislam)
