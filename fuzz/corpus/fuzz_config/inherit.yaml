inherit_from: [a.yaml, b.yaml]
field:
  levels: 8

@@@
field:
  levels: 4
  voxel_m: 0.02
render:
  n_stratified: 32

@@@
inherit_from: a.yaml
render:
  n_surface: 10

@@@
tracking.iterations=3
system.bounds=[0, 1, 0, 1, 0, 1]
render.n_surface=x
