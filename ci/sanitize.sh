#!/usr/bin/env bash
# ASan/UBSan job: builds the unit tests with AddressSanitizer and UndefinedBehaviorSanitizer into
# build-asan/ and runs the unit label.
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
