// Test-only pause points: a crash test must kill the tool at an exact moment (between two
// checkpoints, with a checkpoint's temporary file written but not renamed, while final outputs
// are written), which polling for files cannot hit reliably. With the environment variable
// UNISLAM_TEST_PAUSE_AT=NAME or NAME@K, the K-th call (default the first) of test_pause_point(NAME)
// prints "unislam: test hook: paused at NAME" to stderr and waits until the process is killed.
// Without the variable (every use outside tests) a call returns at once and changes nothing, so
// results never depend on it. The names in use are listed in docs/slam.md ("Crash safety"); the
// kill test is tests/integration/test_kill_resume.cpp.
#pragma once

#include <string>

namespace unislam {

// Whether UNISLAM_TEST_PAUSE_AT is set (read once); lets callers skip building a point's name.
bool test_pause_points_enabled();
// Whether the configured point's name starts with `prefix` (false without the variable).
bool test_pause_point_starts_with(const std::string& prefix);
// Pauses forever when `name` is the configured point and this is its K-th call.
void test_pause_point(const std::string& name);

// Test-only faults, the same way: with UNISLAM_TEST_FAULT_AT=NAME or NAME@K, the K-th call of
// test_fault_point(NAME) throws std::runtime_error("test hook: fault at NAME"); without the
// variable it returns at once. `unislam run` calls "before-tracking:I" and "before-mapping:I"
// before frame I is tracked / mapped, on the thread doing the work (the CLI test of a
// threaded-mode fault, tests/apps/unislam/test_cli.cpp).
bool test_fault_points_enabled();
void test_fault_point(const std::string& name);

}  // namespace unislam
