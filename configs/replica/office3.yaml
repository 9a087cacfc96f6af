# Replica office3: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/office3 --config configs/replica/office3.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-5.3, 3.7, -6.1, 3.4, -1.4, 2]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-5.2, 3.6, -6, 3.3, -1.3, 1.9]
