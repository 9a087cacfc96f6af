#!/usr/bin/env bash
# The README's demo command: installs dependencies, builds the unislam tool (no tests or
# benchmarks, in build-demo/) and runs the main job, `unislam demo`, then prints the report path.
# Extra arguments go to `unislam demo` (e.g. --preset paper, --out DIR).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build-demo}
"$root/ci/build.sh" -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF
bin="$BUILD_DIR/apps/unislam/unislam"
args=("$@")
has_out=0
for a in "${args[@]}"; do [ "$a" = "--out" ] && has_out=1; done
if [ $has_out -eq 0 ]; then args=(--out "$root/demo-out" "${args[@]}"); fi
report=$("$bin" demo "${args[@]}" | tail -n 1)  # the last line names report.html (report.md beside it)
echo "demo report: $report"
