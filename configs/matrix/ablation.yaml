# The paper's ablations as a benchmark matrix (docs/ablation.md, docs/matrix.md): reweighting
# (confidence mask off / tracking only / mapping only / both / all terms), BA strategy (none,
# global, local, global+local, and global+local+llco in `full`) and model design (hash-tri-plane,
# tri-plane-hash, one shared hash grid; hash-hash is `full`), on the sensor variant of two
# synthetic scenes, five seeds, the fast preset. Each run is scored on its trajectory (SE(3)
# alignment), its mesh (co-slam protocol, ground-truth poses for culling), the Depth L1 of the
# culled mesh and the colour rendered every 10th frame; the report writes the three tables with the
# paper's rows (report.ablations). ci/ablation.sh plans, runs and reports it:
#   unislam matrix plan configs/matrix/ablation.yaml --out ablation-out
#   unislam matrix local ablation-out --jobs 2
#   unislam matrix report ablation-out
datasets:
  - {synth: {scene: room, variant: sensor, size: 640x480, frames: 200}}
  - {synth: {scene: office, variant: sensor, size: 640x480, frames: 200}}
presets: [fast]
seeds: [0, 1, 2, 3, 4]
variants:
  full: {}  # both reweightings, global+local+llco: the paper's method
  rw-none: {tracking.reweight.sdf: false, tracking.reweight.depth: false, tracking.reweight.rgb: false,
            mapping.reweight.sdf: false, mapping.reweight.depth: false, mapping.reweight.rgb: false}
  rw-mapping-only: {tracking.reweight.sdf: false, tracking.reweight.depth: false, tracking.reweight.rgb: false}
  rw-tracking-only: {mapping.reweight.sdf: false, mapping.reweight.depth: false, mapping.reweight.rgb: false}
  rw-all-terms: {mapping.reweight.rgb: true}  # the paper's row e): colour masked in mapping too
  ba-none: {mapping.ba: none}
  ba-global: {mapping.ba: global}
  ba-local: {mapping.ba: local}
  ba-global+local: {mapping.ba: global+local}
  design-h-t: {field.appearance_encoding: triplane}  # model design; h-h is `full`
  design-t-h: {field.geometry_encoding: triplane}
  design-shared: {field.decoupled: false}  # one hash grid for both decoders
set: {system.render_every: 10}
evaluations: [traj, {mesh: {protocol: co-slam}}, depth-l1, render]
# The three tables of docs/ablation.md (one per group and scene), the paper's rows appended.
report:
  formats: [md, csv, json]
  ablations:
    - name: reweighting
      caption: "Reweighting (the paper's 'Ablation on loss term reweighting')"
      paper: reweighting
      rows: {rw-none: "a) none", rw-mapping-only: "b) mapping only", rw-tracking-only: "c) tracking only",
             full: "d) both, colour unmasked in mapping (the method)", rw-all-terms: "e) all terms"}
    - name: ba
      caption: "Strategic BA (the paper's 'Ablation of strategic BA')"
      paper: ba
      rows: {ba-none: "none", ba-local: "local", ba-global: "global", ba-global+local: "global + local",
             full: "global + local + LLCO (the method)"}
    - name: design
      caption: "Model design (the paper's 'Ablation of model design'; geometry-appearance encodings)"
      paper: design
      rows: {design-h-t: "h-t: hash geometry, tri-plane appearance", design-t-h: "t-h: tri-plane geometry, hash appearance",
             design-shared: "one hash grid for both decoders", full: "h-h, two hash grids (the method)"}
