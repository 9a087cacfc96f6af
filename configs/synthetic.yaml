# Uni-SLAM on sequences made by `unislam synth`: the Replica values (the generator imitates
# Replica: 640x480, depth in metres, exact poses). Use: unislam run --data DIR --config configs/synthetic.yaml
# Every key here equals the `paper` preset for the synthetic family; they are spelled out so that
# a reader sees the hyperparameters and can copy this file to change them. `unislam run
# --list-keys` lists every other key. Scene bounds come from the dataset (bounds.json) or
# system.bounds; without either they are estimated from the first frame (with a warning).
preset: paper
dataset: synthetic
field:
  voxel_m: 0.01                # finest grid cell
  levels: 16
  features_per_level: 2
  base_resolution: 16
  log2_table_geometry: 16
  log2_table_appearance: 19
  hidden_width: 32
  hidden_layers: 2
render:
  n_stratified: 32
  n_surface: 10
  truncation_m: 0.06
  beta_init: 10.0
  learn_beta: true
  pixel_uncertainty_threshold: 0.01   # CF = 1 when (1 - p)^2 <= this
  weight_threshold: 0.001             # no colour / backward below this weight (0 = exact)
tracking:
  iterations: 8
  rays: 2000
  iterations_without_velocity: 100   # frame 1, which has no constant-velocity prediction (docs/method.md)
  edge_margin_px: 0
  lr_translation: 0.002
  lr_rotation: 0.001
  # Beyond the paper (docs/method.md): the ICP start where it moves the prediction by more than
  # 1 cm or 1 degree and scores a lower loss, and Huber tracking terms; velocity / 0 / 0 is the paper.
  init: icp
  icp_min_shift_m: 0.01
  icp_min_shift_deg: 1.0
  huber_depth_m: 0.05
  huber_rgb: 0.1
mapping:
  # Beyond the paper (docs/method.md): pixels of a moving object, seen in space the map holds as
  # empty, are left out of mapping and keyframes; 0 is the paper.
  moving_margin_m: 0.3
  every: 4                     # constant mapping with global BA every n frames
  rays: 4000
  iterations: 13
  first_frame_iterations: 200
  lr_grid: 0.05
  lr_decoder: 0.005
  lr_pose: 0.0005              # half the paper's 1e-3, measured better here (docs/method.md)
  ba: global+local+llco
  uncertainty_threshold: 0.001 # image-level beta that activates local BA
  local_window: 20
  loop_threshold: 0.95
  loop_min_gap_frames: 100
  replace_periodic: false             # a local BA / LLCO on a periodic frame adds to it (the paper)
  local_ba_cooldown_frames: 0         # no cooldown after a local BA (the paper)
  llco_cooldown_frames: 0             # no cooldown after an LLCO (the paper)
mesh:
  voxel_m: 0.01
