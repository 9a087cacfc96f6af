# The CPU real-time preset on `unislam synth` sequences (what `unislam demo` and the regression
# tests run): fewer rays, iterations and samples than the paper, 2^14 tables and a one-frame
# cooldown after an activated local BA, chosen from the Pareto study (docs/performance.md).
inherit_from: synthetic.yaml
preset: fast
tracking:
  rays: 512
  iterations: 6
mapping:
  rays: 1024
  iterations: 10
  every: 5
  first_frame_iterations: 100
  local_ba_cooldown_frames: 1
render:
  n_stratified: 16
  n_surface: 4
field:
  log2_table_geometry: 14
  log2_table_appearance: 14
