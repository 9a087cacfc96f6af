# Replica office0: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/office0 --config configs/replica/office0.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-3, 3, -4, 2.5, -2, 2.5]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-2.2, 2.6, -3.4, 2.1, -1.4, 2]
