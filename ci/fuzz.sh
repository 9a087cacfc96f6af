#!/usr/bin/env bash
# Fuzzing job (docs/fuzzing.md): installs clang 16 and libFuzzer (install-deps
# --fuzz), builds the harnesses of fuzz/ with ASan + UBSan into build-fuzz/ (only the libraries
# they link), then runs each for SECONDS (default 20) on a copy of its seed corpus in libFuzzer's
# fork mode, which records every crash, leak, out-of-memory and timeout and keeps going.
# Prints per harness executions per second, coverage (features, libFuzzer's `ft:`) and what it
# found; the inputs are kept under $FUZZ_OUT/<harness>/artifacts/ (default build-fuzz/fuzz-run).
# Exits 1 when any harness found something. JOBS: parallel fuzzing processes per harness
# (default 1). FUZZERS: space-separated subset of harnesses to run (default all).
# Usage: ci/fuzz.sh [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
if ! [[ "$seconds" =~ ^[1-9][0-9]*$ ]]; then
  echo "fuzz: SECONDS must be a positive integer, got '$seconds'" >&2
  exit 1
fi
jobs=${JOBS:-1}
if ! [[ "$jobs" =~ ^[1-9][0-9]*$ ]]; then
  echo "fuzz: JOBS must be a positive integer, got '$jobs'" >&2
  exit 1
fi
"$root/ci/install-deps.sh" --fuzz
export BUILD_DIR=${BUILD_DIR:-$root/build-fuzz}
CC=clang-16 CXX=clang++-16 BUILD_TYPE=RelWithDebInfo TARGET=fuzzers JOBS=${BUILD_JOBS:-2} \
  "$root/ci/build.sh" -DUNISLAM_BUILD_FUZZERS=ON -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF

all=$(cd "$root/fuzz/corpus" && ls -d fuzz_* )
fuzzers=${FUZZERS:-$all}
out=${FUZZ_OUT:-$BUILD_DIR/fuzz-run}
rm -rf "$out"
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer-16 || true)}
failed=0
printf '%-18s %10s %9s %8s  %s\n' harness exec/s features corpus findings
for h in $fuzzers; do
  bin="$BUILD_DIR/fuzz/$h"
  if [ ! -x "$bin" ] || [ ! -d "$root/fuzz/corpus/$h" ]; then
    echo "fuzz: unknown harness '$h' (expected one of: $(echo $all))" >&2
    exit 1
  fi
  dir="$out/$h"
  mkdir -p "$dir/corpus" "$dir/artifacts" "$dir/tmp"
  cp "$root/fuzz/corpus/$h/"* "$dir/corpus/"
  # The harness's scratch files and fork mode's job folders go under tmp/.
  TMPDIR="$dir/tmp" "$bin" -fork="$jobs" -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_funcs=0 \
    -artifact_prefix="$dir/artifacts/" "$dir/corpus" >"$dir/log" 2>&1 || true
  # Fork mode's last status "#N: cov: C ft: F corp: K exec/s: E oom/timeout/crash: ..." (it may
  # follow a NEW_FUNC line without a line break).
  last=$(grep -oE '#[0-9]+: cov: [0-9]+ ft: [0-9]+ corp: [0-9]+ exec/s: [0-9]+' "$dir/log" | tail -n 1 || true)
  execs=$(sed -nE 's/.* exec\/s: ([0-9]+).*/\1/p' <<<"$last")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last")
  corp=$(sed -nE 's/.* corp: ([0-9]+).*/\1/p' <<<"$last")
  found=$(cd "$dir/artifacts" && ls | sed -nE 's/^(crash|leak|oom|timeout|slow-unit)-.*/\1/p' | sort | uniq -c |
          awk '{printf "%s%d %s", (NR > 1 ? ", " : ""), $1, $2}')
  if [ -z "$last" ]; then
    found="no status line: the harness did not start (see $dir/log)"
  fi
  printf '%-18s %10s %9s %8s  %s\n' "$h" "${execs:--}" "${ft:--}" "${corp:--}" "${found:-none}"
  if [ -n "$found" ]; then
    failed=1
    for f in "$dir/artifacts"/*; do [ -e "$f" ] && echo "  $f"; done
  fi
done
if [ $failed -ne 0 ]; then
  echo "fuzz: findings above; reproduce one with $BUILD_DIR/fuzz/HARNESS FILE (logs in $out/*/log)" >&2
  exit 1
fi
echo "fuzz: no findings in ${seconds} s per harness"
