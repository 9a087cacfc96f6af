#!/usr/bin/env bash
# ThreadSanitizer job: builds into build-tsan/ (-DUNISLAM_TSAN=ON) only the threaded-mode tests
# and what they link (core to the SLAM system, no CLI, no eval), and runs them under TSan:
# test_core_rng_parallel (parallel_for, which runs its chunks on threads of its own under TSan,
# core/parallel.cpp), test_system_threads (faults on either thread of system.mode=threaded, the
# hooks) and test_system_run's threaded run, which also writes its checkpoints on the background
# writer and resumes. A report fails the job (halt_on_error). ci/tsan.supp holds the suppressions
# (outside libraries only), each with its reason. Times: .ci/run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build-tsan}
# As in ci/sanitize.sh: a clone anywhere reuses the cache despite the debug line tables.
export CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
TARGET="test_core_rng_parallel test_system_threads test_system_run" BUILD_TYPE=RelWithDebInfo "$root/ci/build.sh" -DUNISLAM_TSAN=ON \
  -DUNISLAM_BUILD_TESTS=ON -DUNISLAM_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
cd "$BUILD_DIR"
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$root/ci/tsan.supp}
export UNISLAM_SOURCE_DIR=$root
t0=$(date +%s)
tests/core/test_core_rng_parallel
tests/slam/system/test_system_threads
tests/slam/system/test_system_run --gtest_filter=SlamRun.ThreadedRunTracksEveryFrameAndResumes
echo "tsan: no reports ($(($(date +%s) - t0)) s of tests)"
