# Tracking on hard sequences (docs/slam.md, "Hard frames: measured"): both presets with their
# hard-frame tracking (the geometric start, Huber tracking terms: docs/method.md, "Beyond the
# paper") against the paper's tracking (`paper-tracking`: constant-velocity start, squared
# terms), on the clean, degraded and sensor variants of room and office, five seeds, scored on
# the trajectory (SE(3) alignment). No mesh: the question is whether tracking holds.
#   unislam matrix plan configs/matrix/hard-sequences.yaml --out hard-out
#   unislam matrix local hard-out --jobs 1
#   unislam matrix report hard-out
# (--set presets=[fast] or seeds=[0, 1, 2] narrows it; the fast cells take about 30 s each on
# two cores, the paper cells about 3 minutes.)
datasets:
  - {synth: {scene: room, variant: clean, size: 640x480, frames: 200}, name: room-clean}
  - {synth: {scene: room, variant: degraded, size: 640x480, frames: 200}, name: room-degraded}
  - {synth: {scene: room, variant: sensor, size: 640x480, frames: 200}, name: room-sensor}
  - {synth: {scene: office, variant: clean, size: 640x480, frames: 200}, name: office-clean}
  - {synth: {scene: office, variant: degraded, size: 640x480, frames: 200}, name: office-degraded}
  - {synth: {scene: office, variant: sensor, size: 640x480, frames: 200}, name: office-sensor}
presets: [fast, paper]
seeds: [0, 1, 2, 3, 4]
variants:
  hard: {}  # the presets as shipped
  paper-tracking: {tracking.init: velocity, tracking.huber_depth_m: 0, tracking.huber_rgb: 0}
set: {mesh.write: false, system.checkpoint_every: 0}
evaluations: [traj]
threads: 2
