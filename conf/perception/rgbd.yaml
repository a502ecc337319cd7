# Objects from a depth camera's point cloud (the paper's environmental perception module): the supporting
# plane by RANSAC near the up direction, the points above it in clusters, a yaw-only oriented box per cluster.
name: rgbd
# the table's normal in the cloud's frame (the robot's: z up)
up: [0.0, 0.0, 1.0]
# largest angle (degrees) between up and the supporting plane's normal
max_tilt_deg: 20.0
# [[x_min, y_min, z_min], [x_max, y_max, z_max]] in the robot's frame; points outside are ignored (null: none)
workspace: [[0.25, -0.7, 0.6], [1.2, 0.7, 1.3]]
plane_threshold_m: 0.01
cluster_tolerance_m: 0.02
voxel_m: 0.005
min_height_m: 0.012
max_height_m: 0.5
min_points: 30
# known objects: a box standing near one of them with its size takes its name (others: object_<k>)
objects: ${cell.objects}
# more objects than this is an error (null: any number)
max_objects: null
seed: ${seed}
