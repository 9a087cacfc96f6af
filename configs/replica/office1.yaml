# Replica office1: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/office1 --config configs/replica/office1.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-2, 3.2, -1.7, 2.7, -1.2, 2]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-1.9, 3.1, -1.6, 2.6, -1.1, 1.8]
