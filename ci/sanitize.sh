#!/usr/bin/env bash
# ASan/UBSan job: builds the unit tests with sanitizers into build-asan/ and runs the unit label.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build-asan}
BUILD_TYPE=RelWithDebInfo "$root/ci/build.sh" -DUNISLAM_SANITIZE=ON -DUNISLAM_BUILD_BENCHMARKS=OFF
cd "$BUILD_DIR"
ctest --output-on-failure -j "${JOBS:-2}" -L unit
