# End-to-end regression on tiny synthetic sequences through the command-line tool (synth -> run
# -> eval). Thresholds and how they were set: docs/regression.md.
unislam_add_test(test_integration_regression SOURCES test_regression.cpp
                 DEPS unislam_core nlohmann_json::nlohmann_json LABELS integration TIMEOUT 1200)
target_compile_definitions(test_integration_regression PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_regression unislam)
# SIGKILL at named moments of `unislam run`, then --resume: the outputs of an uninterrupted run.
unislam_add_test(test_integration_kill_resume SOURCES test_kill_resume.cpp LABELS integration TIMEOUT 600)
target_compile_definitions(test_integration_kill_resume PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_kill_resume unislam)
# `unislam demo` on tiny data: the data cache keyed by its options, exit 1 on a failed step.
unislam_add_test(test_integration_demo SOURCES test_demo.cpp DEPS nlohmann_json::nlohmann_json LABELS integration
                 TIMEOUT 900)
target_compile_definitions(test_integration_demo PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_demo unislam)
# docs/own-data.md's commands on a TUM-style folder without "freiburg" in its name: dataset init,
# dataset info, run, eval traj, eval mesh, report.
unislam_add_test(test_integration_own_data SOURCES test_own_data.cpp DEPS nlohmann_json::nlohmann_json
                 LABELS integration TIMEOUT 600)
target_compile_definitions(test_integration_own_data PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_own_data unislam)
# report.html of a tiny demo in headless chromium (ci/install-deps.sh --browser installs it):
# no console errors, every image and SVG drawn, a screenshot that is not blank.
unislam_add_test(test_integration_browser SOURCES test_browser.cpp DEPS unislam_core nlohmann_json::nlohmann_json
                 LABELS integration TIMEOUT 600)
target_compile_definitions(test_integration_browser PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_browser unislam)
# `unislam matrix local` killed (the whole process group, SIGKILL) after its first cell is done,
# then started again: it finishes without redoing the done cells, and its metrics equal those
# of an uninterrupted matrix; SIGTERM, a failed cell, and a cell against the commands by hand.
unislam_add_test(test_integration_matrix SOURCES test_matrix.cpp DEPS unislam_core LABELS integration TIMEOUT 600)
target_compile_definitions(test_integration_matrix PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_matrix unislam)
# A real one-node Slurm cluster (munged, slurmctld, slurmd in a temporary folder) runs a 4-cell
# matrix submitted with `unislam matrix slurm --submit`; exit 77 (skipped) where the daemons
# cannot start. ci/install-deps.sh --slurm installs the packages.
add_test(NAME test_integration_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_matrix.sh $<TARGET_FILE:unislam>)
set_tests_properties(test_integration_slurm PROPERTIES LABELS slurm TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL ON)
# A 10-frame fast run at 1 and at 2 threads: byte-identical traj.txt and mesh.ply.
unislam_add_test(test_integration_threads SOURCES test_threads.cpp LABELS integration TIMEOUT 600)
target_compile_definitions(test_integration_threads PRIVATE UNISLAM_BIN="$<TARGET_FILE:unislam>")
add_dependencies(test_integration_threads unislam)
