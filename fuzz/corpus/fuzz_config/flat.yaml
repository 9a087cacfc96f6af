# comment
preset: paper
dataset: replica
field:
  voxel_m: 0.01  # finest
  levels: 16
tracking:
  iterations: 10
  enabled: true
system:
  bounds: [-1.5, 1.5, -1, 1, 0, 2.5]
  name: "room 0"
