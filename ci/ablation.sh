#!/usr/bin/env bash
# The paper's ablations on a degraded synthetic sequence (docs/ablation.md): reweighting
# (confidence mask off / tracking only / mapping only / both / all terms), BA strategy (none, global,
# local, global+local, global+local+llco) and model design (encodings of the geometry and the
# appearance decoder: hash-hash is the method, hash-triplane, triplane-hash, and one hash grid
# shared by both decoders; docs/field.md, "Encodings"). Builds the tool if needed, synthesises the data,
# runs every variant for every seed (synchronous mode: each run is a pure function of its seed),
# scores each with `unislam eval` (co-slam protocol) and writes the tables with `unislam report`.
# Finished runs are kept and skipped, so an interrupted job resumes where it stopped.
#
# Environment (defaults in brackets): OUT [ablation-out], SCENE [room], SIZE [320x240],
# FRAMES [200], SEEDS ["0 1 2 3"], PRESET [fast], BIN [build the tool into build-demo/].
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
OUT=${OUT:-$root/ablation-out}
SCENE=${SCENE:-room}
SIZE=${SIZE:-320x240}
FRAMES=${FRAMES:-200}
SEEDS=${SEEDS:-0 1 2 3}
PRESET=${PRESET:-fast}
if [ -z "${BIN:-}" ]; then
  "$root/ci/install-deps.sh"
  export BUILD_DIR=${BUILD_DIR:-$root/build-demo}
  "$root/ci/build.sh" -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF >&2
  BIN="$BUILD_DIR/apps/unislam/unislam"
fi
data="$OUT/data/$SCENE-degraded-$SIZE-$FRAMES"
runs="$OUT/runs"
mkdir -p "$runs"
[ -f "$data/traj.txt" ] || "$BIN" --log-level warning synth --scene "$SCENE" --variant degraded --size "$SIZE" \
  --frames "$FRAMES" --out "$data" >&2

run() {  # name seed [--set ...]
  local name=$1 seed=$2
  shift 2
  local dir="$runs/$name-s$seed"
  if [ -f "$dir/metrics/render.json" ]; then echo "$name seed $seed: done before" >&2; return; fi
  # --resume: an unfinished run goes on from its checkpoint (the synchronous loop ends exactly
  # where an uninterrupted run would), or starts afresh where it has none.
  "$BIN" --log-level warning run --data "$data" --preset "$PRESET" --out "$dir" --seed "$seed" --resume \
    --set system.label="$name" --set system.render_every=10 "$@" > "$dir.log" 2>&1 ||
    { echo "$name seed $seed: run failed, see $dir.log" >&2; return 1; }
  mkdir -p "$dir/metrics"
  "$BIN" eval traj --gt "$data/traj.txt" --est "$dir/traj.txt" --json > "$dir/metrics/traj.json"
  "$BIN" --log-level warning eval mesh --gt "$data/mesh.ply" --rec "$dir/mesh.ply" --protocol co-slam --data "$data" \
    --json > "$dir/metrics/mesh.json"
  "$BIN" eval render --gt-dir "$data/results" --est-dir "$dir/renders/color" --json > "$dir/metrics/render.json.tmp"
  mv "$dir/metrics/render.json.tmp" "$dir/metrics/render.json"  # the marker of a finished run
  echo "$name seed $seed: done" >&2
}

t_off=(--set tracking.reweight.sdf=false --set tracking.reweight.depth=false --set tracking.reweight.rgb=false)
m_off=(--set mapping.reweight.sdf=false --set mapping.reweight.depth=false --set mapping.reweight.rgb=false)
for seed in $SEEDS; do
  run full "$seed"  # both reweightings, global+local+llco: the paper's method
  run rw-none "$seed" "${t_off[@]}" "${m_off[@]}"
  run rw-mapping-only "$seed" "${t_off[@]}"
  run rw-tracking-only "$seed" "${m_off[@]}"
  run rw-all-terms "$seed" --set mapping.reweight.rgb=true  # the paper's row e): colour masked in mapping too
  run ba-none "$seed" --set mapping.ba=none
  run ba-global "$seed" --set mapping.ba=global
  run ba-local "$seed" --set mapping.ba=local
  run ba-global+local "$seed" --set mapping.ba=global+local
  run design-h-t "$seed" --set field.appearance_encoding=triplane  # model design; h-h is `full`
  run design-t-h "$seed" --set field.geometry_encoding=triplane
  run design-shared "$seed" --set field.decoupled=false  # one hash grid for both decoders
done
"$BIN" report "$runs"/*-s*/ --out "$OUT/report" >&2
echo "$OUT/report/tables.md"
