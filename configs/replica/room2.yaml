# Replica room2: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/room2 --config configs/replica/room2.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-1, 6.1, -3.4, 1.9, -3.1, 0.8]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-0.9, 6, -3.3, 1.8, -3, 0.7]
