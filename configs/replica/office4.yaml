# Replica office4: the paper's Replica values plus this scene's boxes in metres, world frame
# of the dataset's traj.txt (the scene boxes Co-SLAM publishes for its Replica configs; the
# field's box, and the tighter marching-cubes box). Use:
#   unislam run --data DIR/Replica/office4 --config configs/replica/office4.yaml
inherit_from: ../replica.yaml
system:
  bounds: [-1.4, 5.5, -2.5, 4.4, -1.4, 1.8]   # xmin, xmax, ymin, ymax, zmin, zmax
mesh:
  bounds: [-1.3, 5.4, -2.4, 4.3, -1.3, 1.7]
