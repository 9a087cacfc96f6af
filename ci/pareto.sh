#!/usr/bin/env bash
# The Pareto study that chooses the `fast` preset (docs/performance.md, "Pareto study"): one
# factor at a time around the preset (rays, iterations, samples, table sizes, mapping cadence,
# the bounds on the strategic BA's extra mappings), the previous fast preset and the `paper`
# preset, on clean synthetic scenes, every configuration for every seed. Builds
# the tool if needed, synthesises the data, runs each configuration (synchronous mode: a run is a
# pure function of its seed, but FPS is this machine's), scores it with `unislam eval` (co-slam
# protocol) and writes accuracy and ATE against FPS with `unislam report --pareto`.
# Finished runs are kept and skipped, so an interrupted job resumes where it stopped; a failed run
# prints its log and the sweep goes on (exit status 1 at the end).
#
# Environment (defaults in brackets): OUT [pareto-out], SCENES ["room office"], SIZE [640x480],
# FRAMES [300], SEEDS ["0 1"], THREADS [2], CONFIGS [every name below], BIN [build the tool into
# build-demo/].
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

# The sweep, one configuration a line: name, preset, then `key=value` overrides (`--set`). Each
# line changes one factor of the `fast` preset (slam/system/options.cpp, preset_options), so a
# row of the table reads as the cost or gain of that one factor; `fast-v1` is the preset before
# the first study chose the present one. Add a line to extend the sweep.
sweep=(
  "fast          fast"
  "fast-v1       fast  render.n_stratified=24 render.n_surface=8 field.log2_table_geometry=16 field.log2_table_appearance=16 mapping.local_ba_cooldown_frames=0"
  "t-rays-256    fast  tracking.rays=256"
  "t-rays-1024   fast  tracking.rays=1024"
  "t-it-4        fast  tracking.iterations=4"
  "t-it-8        fast  tracking.iterations=8"
  "m-rays-512    fast  mapping.rays=512"
  "m-rays-2048   fast  mapping.rays=2048"
  "m-it-5        fast  mapping.iterations=5"
  "m-it-15       fast  mapping.iterations=15"
  "samples-12+4  fast  render.n_stratified=12 render.n_surface=4"
  "samples-24+8  fast  render.n_stratified=24 render.n_surface=8"
  "tables-12     fast  field.log2_table_geometry=12 field.log2_table_appearance=12"
  "tables-16     fast  field.log2_table_geometry=16 field.log2_table_appearance=16"
  "every-3       fast  mapping.every=3"
  "every-8       fast  mapping.every=8"
  "cooldown-0    fast  mapping.local_ba_cooldown_frames=0"
  "cooldown-4    fast  mapping.local_ba_cooldown_frames=4"
  "replace       fast  mapping.replace_periodic=true"
  "local-x1      fast  mapping.local_iteration_factor=1"
  "paper         paper"
)
all_names=$(for line in "${sweep[@]}"; do read -r n _ <<< "$line"; echo "$n"; done)  # one a line
all_list=$(paste -sd' ' <<< "$all_names")

OUT=${OUT:-$root/pareto-out}
SCENES=${SCENES:-room office}
SIZE=${SIZE:-640x480}
FRAMES=${FRAMES:-300}
SEEDS=${SEEDS:-0 1}
THREADS=${THREADS:-2}
CONFIGS=${CONFIGS:-$all_list}
for c in $CONFIGS; do  # a typo would silently shrink the study
  grep -qxF -- "$c" <<< "$all_names" || { echo "CONFIGS: unknown configuration '$c' (known: $all_list)" >&2; exit 2; }
done
if [ -z "${BIN:-}" ]; then
  "$root/ci/install-deps.sh"
  export BUILD_DIR=${BUILD_DIR:-$root/build-demo}
  "$root/ci/build.sh" -DUNISLAM_BUILD_TESTS=OFF -DUNISLAM_BUILD_BENCHMARKS=OFF >&2
  BIN="$BUILD_DIR/apps/unislam/unislam"
fi

# Runs of one size and length only are comparable; they live apart from other settings' runs.
data_root="$OUT/data/$SIZE-$FRAMES"
runs="$OUT/runs/$SIZE-$FRAMES"
mkdir -p "$data_root" "$runs"
for scene in $SCENES; do
  data="$data_root/$scene"  # the folder name is the scene's name in the report
  [ -f "$data/traj.txt" ] && continue
  rm -rf "$data.tmp"  # synthesise aside, then move: an interrupted synth leaves no half folder
  "$BIN" --log-level warning synth --scene "$scene" --size "$SIZE" --frames "$FRAMES" --out "$data.tmp" >&2
  mv "$data.tmp" "$data"
done

known_keys=$("$BIN" run --list-keys | awk '{print $1}')
failed=0

run() {  # scene seed name preset [key=value ...]
  local scene=$1 seed=$2 name=$3 preset=$4
  shift 4
  local data="$data_root/$scene" dir="$runs/$scene/$name-s$seed"
  local log="$dir.log"
  if [ -f "$dir/metrics/mesh.json" ]; then echo "$name $scene seed $seed: done before" >&2; return; fi
  local sets=() kv
  for kv in "$@"; do sets+=(--set "$kv"); done
  rm -rf "$dir"  # an unfinished run starts again: its FPS must come from one uninterrupted run
  mkdir -p "$runs/$scene"
  "$BIN" --log-level warning run --data "$data" --preset "$preset" --seed "$seed" --threads "$THREADS" --out "$dir" \
    --set system.label="$name" "${sets[@]}" > "$log" 2>&1 ||
    { echo "$name $scene seed $seed: run failed, see $log" >&2; return 1; }
  mkdir -p "$dir/metrics"
  "$BIN" --threads "$THREADS" eval traj --gt "$data/traj.txt" --est "$dir/traj.txt" --json \
    > "$dir/metrics/traj.json" 2>> "$log" ||
    { echo "$name $scene seed $seed: eval traj failed, see $log" >&2; return 1; }
  "$BIN" --threads "$THREADS" --log-level warning eval mesh --gt "$data/mesh.ply" --est "$dir/mesh.ply" \
    --protocol co-slam --data "$data" --json > "$dir/metrics/mesh.json.tmp" 2>> "$log" ||
    { echo "$name $scene seed $seed: eval mesh failed, see $log" >&2; return 1; }
  mv "$dir/metrics/mesh.json.tmp" "$dir/metrics/mesh.json"  # the marker of a finished run
  echo "$name $scene seed $seed: done" >&2
}

# Seeds outermost, so a partial sweep already has every configuration once.
for seed in $SEEDS; do
  for scene in $SCENES; do
    for line in "${sweep[@]}"; do
      read -r -a f <<< "$line"
      name=${f[0]} preset=${f[1]}
      grep -qxF -- "$name" <<< "$(tr ' ' '\n' <<< "$CONFIGS")" || continue
      bad=""
      for kv in "${f[@]:2}"; do  # every key must exist before an hour is spent on the run
        grep -qxF -- "${kv%%=*}" <<< "$known_keys" || bad+=" ${kv%%=*}"
      done
      if [ -n "$bad" ]; then
        echo "$name $scene seed $seed: unknown key(s)$bad (see unislam run --list-keys)" >&2
        failed=$((failed + 1))
        continue
      fi
      run "$scene" "$seed" "$name" "$preset" "${f[@]:2}" || failed=$((failed + 1))
    done
  done
done

# Every finished run of these scenes at this size and length, also those of earlier invocations
# with other CONFIGS or SEEDS: the study grows by adding lines and rerunning.
finished=()
for scene in $SCENES; do
  for m in "$runs/$scene"/*/metrics/mesh.json; do
    [ -f "$m" ] && finished+=("${m%/metrics/mesh.json}")
  done
done
if [ ${#finished[@]} -eq 0 ]; then echo "no finished runs to report" >&2; exit 1; fi
"$BIN" report --pareto "${finished[@]}" --out "$OUT/report" --overwrite >&2
echo "$OUT/report/pareto.md"
if [ "$failed" -gt 0 ]; then echo "$failed run(s) failed" >&2; exit 1; fi
