# Replica room1: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/room1 --config configs/replica/room1.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-5.6, 1.4, -3.2, 2.8, -1.6, 1.8]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-5.6, 1.4, -3.2, 2.8, -1.6, 1.8]
