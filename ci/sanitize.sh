#!/usr/bin/env bash
# ASan/UBSan job: builds the unit tests and the tool with AddressSanitizer and
# UndefinedBehaviorSanitizer into build-asan/ and runs the unit label, then end to end through the
# sanitized tool on tiny data: a `fast` run of 10 synthetic 64x48 frames in the synchronous and
# in the threaded mode, and a kill and resume (two cases of the kill/resume integration test).
# -O2 with line tables only (-g1): sanitizer reports keep file:line stack traces, the cold build
# is shorter than with full debug information, and the SLAM tests stay fast enough.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build-asan}
# With debug information ccache hashes the build folder's absolute path by default, so a fresh
# clone elsewhere missed every object; without it (line tables may then name the first clone's
# folder as the compile directory) a clone anywhere reuses the cache.
export CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
BUILD_TYPE=RelWithDebInfo "$root/ci/build.sh" -DUNISLAM_SANITIZE=ON -DUNISLAM_BUILD_TESTS=ON \
  -DUNISLAM_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
cd "$BUILD_DIR"
# halt_on_error: the first report fails the test; detect_leaks: a leak is an error too.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
ctest --output-on-failure -j "${JOBS:-2}" --timeout 900 -L unit

# End to end. The preset's tables (2^16 rows and more) and mesh voxel are made smaller so that a
# run takes seconds, not minutes, under the sanitizers; every stage of the run still executes
# (tracking, mapping with BA, the background checkpoint writer every 4 frames, meshing).
bin=$BUILD_DIR/apps/unislam/unislam
e2e=$(mktemp -d)
trap 'rm -rf "$e2e"' EXIT
"$bin" --log-level warning synth --scene room --frames 10 --size 64x48 --seed 0 --out "$e2e/data" >/dev/null
for mode in sync threaded; do
  t0=$(date +%s)
  "$bin" --log-level warning run --data "$e2e/data" --out "$e2e/$mode" --preset fast --seed 0 \
    --set system.mode=$mode --set field.log2_table_geometry=12 --set field.log2_table_appearance=12 \
    --set mesh.voxel_m=0.08 --set system.checkpoint_every=4 >/dev/null
  poses=$(grep -cv '^#' "$e2e/$mode/traj.txt" || true)
  if [ "$poses" -ne 10 ]; then
    echo "sanitize: the $mode run wrote $poses poses to traj.txt, expected 10" >&2
    exit 1
  fi
  echo "sanitize: fast run, $mode mode, 10 frames: $(($(date +%s) - t0)) s, no report"
done
# SIGKILL between two checkpoints and while the background writer is mid-file, then --resume:
# the outputs of the uninterrupted run, byte for byte (the other cases repeat the same paths at
# other moments and would add minutes under the sanitizers).
UNISLAM_SOURCE_DIR=$root tests/integration/test_integration_kill_resume \
  --gtest_filter='KillResume.BetweenCheckpoints:KillResume.WhileABackgroundWriteIsInFlightAndTheLoopGoesOn'
