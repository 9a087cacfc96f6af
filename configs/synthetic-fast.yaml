# The CPU real-time preset on `unislam synth` sequences (what `unislam demo` and the regression
# tests run): fewer rays, iterations and samples than the paper (method.md "Presets").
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
render:
  n_stratified: 24
  n_surface: 8
field:
  log2_table_appearance: 16
