# Replica office2: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/office2 --config configs/replica/office2.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-3.6, 3.2, -3, 5.5, -1.4, 1.7]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-3.5, 3.1, -2.9, 5.4, -1.3, 1.6]
