# Replica room0: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/room0 --config configs/replica/room0.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-1, 7, -1.3, 3.7, -1.7, 1.4]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-1, 7, -1.3, 3.7, -1.7, 1.4]
