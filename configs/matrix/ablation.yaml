# The paper's ablations as a benchmark matrix (docs/ablation.md, docs/matrix.md): reweighting
# (confidence mask off / tracking only / mapping only / both / all terms), BA strategy (none,
# global, local, global+local, and global+local+llco in `full`) and model design (hash-tri-plane,
# tri-plane-hash, one shared hash grid; hash-hash is `full`), on the sensor variant of two
# synthetic scenes, five seeds, the fast preset. Each run is scored on its trajectory (SE(3)
# alignment), its mesh (co-slam protocol, ground-truth poses for culling) and the colour rendered
# every 10th frame. ci/ablation.sh plans, runs and reports it:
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
evaluations: [traj, {mesh: {protocol: co-slam}}, render]
