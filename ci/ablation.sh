#!/usr/bin/env bash
# The paper's ablations (docs/ablation.md): the benchmark matrix configs/matrix/ablation.yaml
# (reweighting, BA strategy and model design variants; docs/matrix.md) planned, run on this
# machine and reported by `unislam matrix plan`, `matrix local` and `matrix report`. Builds the
# tool if needed. Every run is a pure function of data, options and seed (synchronous mode), each
# cell is skipped once done and resumed from its checkpoint when interrupted, so an interrupted
# job goes on where it stopped when started again with the same settings.
#
# Environment (defaults: the spec's, in brackets): OUT [ablation-out], SCENES [room office],
# VARIANT [sensor] (synth variant: clean, degraded, sensor), SIZE [640x480], FRAMES [200],
# SEEDS ["0 1 2 3 4"], PRESET [fast], VARIANTS [all 12; e.g. "full rw-none"], JOBS [1] (cells at
# once, the threads divided among them), THREADS [all cores], BIN [build the tool into
# build-demo/]. Another setting is another matrix: use another OUT (a folder planned from other
# settings is refused, so results never mix).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
OUT=${OUT:-$root/ablation-out}
JOBS=${JOBS:-1}
if [ -z "${BIN:-}" ]; then
  "$root/ci/install-deps.sh"
  export BUILD_DIR=${BUILD_DIR:-$root/build-demo}
  "$root/ci/build.sh" -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF >&2
  BIN="$BUILD_DIR/apps/unislam/unislam"
fi

list() { sed 's/  */, /g' <<< "$*"; }  # "0 1 2" -> "0, 1, 2"
sets=()
if [ -n "${SCENES:-}" ]; then
  recipes=""
  for s in $SCENES; do recipes+="${recipes:+, }{synth: {scene: $s, variant: sensor, size: 640x480, frames: 200}}"; done
  sets+=(--set "datasets=[$recipes]")
fi
[ -n "${VARIANT:-}" ] && sets+=(--set "synth.variant=$VARIANT")
[ -n "${SIZE:-}" ] && sets+=(--set "synth.size=$SIZE")
[ -n "${FRAMES:-}" ] && sets+=(--set "synth.frames=$FRAMES")
[ -n "${SEEDS:-}" ] && sets+=(--set "seeds=[$(list $SEEDS)]")
[ -n "${PRESET:-}" ] && sets+=(--set "presets=[$PRESET]")
[ -n "${VARIANTS:-}" ] && sets+=(--set "variants.only=[$(list $VARIANTS)]")

threads=()
[ -n "${THREADS:-}" ] && threads=(--threads "$THREADS")
"$BIN" --log-level warning matrix plan "$root/configs/matrix/ablation.yaml" --out "$OUT" "${sets[@]}" >&2
# A failed cell (row e) collapses at 640x480, docs/ablation.md) still leaves the others' tables:
# report them, list the failed cells as missing, and exit with matrix local's status.
status=0
"$BIN" --log-level warning "${threads[@]}" matrix local "$OUT" --jobs "$JOBS" >&2 || status=$?
"$BIN" matrix report "$OUT" >&2
echo "$OUT/report/tables.md"
exit "$status"
