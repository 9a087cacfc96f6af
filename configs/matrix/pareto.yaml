# The Pareto study that chooses the `fast` preset (docs/performance.md, "Pareto study") as a
# benchmark matrix (docs/matrix.md): one factor at a time around the preset, the previous fast
# preset (`fast-v1`) and the `paper` preset, on clean synthetic scenes at 640x480, 300 frames,
# seeds 0 and 1, the same configurations as ci/pareto.sh. FPS is this machine's, so each cell
# runs alone with two threads (`unislam matrix local DIR --jobs 1`) and an interrupted cell
# starts again instead of resuming (resume: false). `unislam matrix report DIR` writes
# pareto.md, pareto.csv and pareto.png.
datasets:
  - {synth: {scene: room, size: 640x480, frames: 300}}
  - {synth: {scene: office, size: 640x480, frames: 300}}
presets: [fast]
seeds: [0, 1]
variants:
  fast: {}
  fast-v1: {render.n_stratified: 24, render.n_surface: 8, field.log2_table_geometry: 16,
            field.log2_table_appearance: 16, mapping.local_ba_cooldown_frames: 0}
  t-rays-256: {tracking.rays: 256}
  t-rays-1024: {tracking.rays: 1024}
  t-it-4: {tracking.iterations: 4}
  t-it-8: {tracking.iterations: 8}
  m-rays-512: {mapping.rays: 512}
  m-rays-2048: {mapping.rays: 2048}
  m-it-5: {mapping.iterations: 5}
  m-it-15: {mapping.iterations: 15}
  samples-12+4: {render.n_stratified: 12, render.n_surface: 4}
  samples-24+8: {render.n_stratified: 24, render.n_surface: 8}
  tables-12: {field.log2_table_geometry: 12, field.log2_table_appearance: 12}
  tables-16: {field.log2_table_geometry: 16, field.log2_table_appearance: 16}
  every-3: {mapping.every: 3}
  every-8: {mapping.every: 8}
  cooldown-0: {mapping.local_ba_cooldown_frames: 0}
  cooldown-4: {mapping.local_ba_cooldown_frames: 4}
  replace: {mapping.replace_periodic: true}
  local-x1: {mapping.local_iteration_factor: 1}
  paper: {preset: paper}  # a variant's `preset` replaces the matrix's
threads: 2
resume: false
evaluations: [traj, {mesh: {protocol: co-slam}}]
report: {pareto: true}
