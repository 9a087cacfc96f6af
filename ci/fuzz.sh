#!/usr/bin/env bash
# Fuzzing job (docs/fuzzing.md): installs clang 16 and libFuzzer (install-deps --fuzz),
# builds the harnesses of fuzz/ with ASan + UBSan into build-fuzz/ (only the libraries they
# link), then fuzzes each for SECONDS (default 20) on a copy of its seed corpus. A harness that
# stops on a finding (crash, leak, out-of-memory, timeout, slow unit) is restarted on the grown
# corpus until its time is up, so one bug does not hide the next. Prints per harness executions
# per second, coverage (features, libFuzzer's `ft:`), corpus size and what it found; the inputs
# are kept under $FUZZ_OUT/<harness>/artifacts/ (default build-fuzz/fuzz-run). Exits 1 when any
# harness found something. JOBS: fuzzing processes per harness, sharing its corpus (default 1).
# FUZZERS: space-separated subset of the harnesses (default all).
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
all=$(cd "$root/fuzz/corpus" && ls -d fuzz_*)
fuzzers=${FUZZERS:-$all}
for h in $fuzzers; do
  if [ ! -d "$root/fuzz/corpus/$h" ]; then
    echo "fuzz: unknown harness '$h' (expected one of: $(echo $all))" >&2
    exit 1
  fi
done

"$root/ci/install-deps.sh" --fuzz
export BUILD_DIR=${BUILD_DIR:-$root/build-fuzz}
CC=clang-16 CXX=clang++-16 BUILD_TYPE=RelWithDebInfo TARGET=fuzzers JOBS=${BUILD_JOBS:-2} \
  "$root/ci/build.sh" -DUNISLAM_BUILD_FUZZERS=ON -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF

out=${FUZZ_OUT:-$BUILD_DIR/fuzz-run}
rm -rf "$out"
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer-16 || true)}
failed=0
printf '%-18s %10s %9s %8s  %s\n' harness exec/s features corpus findings
for h in $fuzzers; do
  bin="$BUILD_DIR/fuzz/$h"
  dir="$out/$h"
  mkdir -p "$dir/corpus" "$dir/artifacts" "$dir/tmp"
  cp "$root/fuzz/corpus/$h/"* "$dir/corpus/"
  # JOBS processes, each rerun after a finding until the harness's time is up; the harnesses'
  # scratch folders go under tmp/.
  t0=$(date +%s)
  for j in $(seq 1 "$jobs"); do
    (
      while left=$((t0 + seconds - $(date +%s))) && [ "$left" -gt 0 ]; do
        TMPDIR="$dir/tmp" "$bin" -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
          -print_funcs=0 -artifact_prefix="$dir/artifacts/" "$dir/corpus" >>"$dir/log.$j" 2>&1 || true
      done
    ) &
  done
  wait
  elapsed=$(($(date +%s) - t0))
  units=$(cat "$dir"/log.* | sed -nE 's/^stat::number_of_executed_units: *([0-9]+).*/\1/p' |
          awk '{n += $1} END {print n + 0}')
  execs=$((units / (elapsed > 0 ? elapsed : 1)))
  # Features as process 1 last reported them (every run starts from the whole shared corpus).
  ft=$(grep -oE ' ft: [0-9]+' "$dir/log.1" | tail -n 1 | tr -dc '0-9' || true)
  corp=$(ls "$dir/corpus" | wc -l)
  found=$(cd "$dir/artifacts" && ls | sed -nE 's/^(crash|leak|oom|timeout|slow-unit)-.*/\1/p' | sort | uniq -c |
          awk '{printf "%s%d %s", (NR > 1 ? ", " : ""), $1, $2}')
  if [ -z "$ft" ]; then
    found="the harness did not start (see $dir/log.1)"
  fi
  printf '%-18s %10s %9s %8s  %s\n' "$h" "$execs" "${ft:--}" "$corp" "${found:-none}"
  if [ -n "$found" ]; then
    failed=1
    for f in "$dir/artifacts"/*; do [ -e "$f" ] && echo "  $f"; done
  fi
done
if [ $failed -ne 0 ]; then
  echo "fuzz: findings above; reproduce one with $BUILD_DIR/fuzz/HARNESS FILE (logs: $out/*/log.*)" >&2
  exit 1
fi
echo "fuzz: no findings in ${seconds} s per harness"
