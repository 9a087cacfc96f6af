# Tests of the evaluation suite: analytic cases and brute-force oracles written here.
unislam_add_test(test_eval_trajectory SOURCES test_trajectory.cpp DEPS unislam_eval)
unislam_add_test(test_eval_recon SOURCES test_recon.cpp DEPS unislam_eval)
unislam_add_test(test_eval_culling SOURCES test_culling.cpp DEPS unislam_eval)
unislam_add_test(test_eval_depth_l1 SOURCES test_depth_l1.cpp DEPS unislam_eval)
unislam_add_test(test_eval_unseen SOURCES test_unseen.cpp DEPS unislam_eval)
unislam_add_test(test_eval_image SOURCES test_image.cpp DEPS unislam_eval)
unislam_add_test(test_eval_protocol SOURCES test_protocol.cpp DEPS unislam_eval)
unislam_add_test(test_eval_pipeline SOURCES test_pipeline.cpp DEPS unislam_eval)
set_source_files_properties(test_trajectory.cpp test_recon.cpp test_culling.cpp test_depth_l1.cpp test_pipeline.cpp
                            test_unseen.cpp
                            PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
# The command line, end to end (needs the binary with its eval subcommand).
unislam_add_test(test_eval_cli SOURCES test_cli.cpp DEPS unislam_eval LABELS integration TIMEOUT 300)
target_compile_definitions(test_eval_cli PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_eval_cli unislam)
# `eval traj` through the tool on small files (EuRoC, --t-offset, RPE units, bad input): seconds.
unislam_add_test(test_eval_traj_cli SOURCES test_traj_cli.cpp DEPS unislam_core nlohmann_json::nlohmann_json)
target_compile_definitions(test_eval_traj_cli PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_eval_traj_cli unislam)
# LPIPS with a model file (`eval render --lpips-model`): a tiny ONNX network written by the test
# with Debian's python3-onnx (ci/install-deps.sh --onnx), against numpy. Exit 77 (skipped, reason
# on stderr) where python3-onnx is missing, except under ci/test.sh (UNISLAM_CI=1): a failure.
add_test(NAME test_eval_lpips COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_lpips.py $<TARGET_FILE:unislam>)
set_tests_properties(test_eval_lpips PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
