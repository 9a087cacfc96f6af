#!/usr/bin/env bash
# The README's demo command: installs dependencies, builds the unislam tool and runs the main job.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/ci/install-deps.sh"
export BUILD_DIR=${BUILD_DIR:-$root/build}
"$root/ci/build.sh"
bin="$BUILD_DIR/apps/unislam/unislam"
if "$bin" demo --help >/dev/null 2>&1; then
  out=${1:-$root/demo-out}
  "$bin" demo --out "$out"
  echo "demo report: $out/report.md"
else
  # The main job lands with the SLAM system; until then show what the tool can do.
  "$bin" --help
fi
