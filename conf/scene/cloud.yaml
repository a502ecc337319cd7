# The online scene from a point-cloud file (.pcd ascii/binary/binary_compressed, .ply) or a ROS 2 bag, seen through the
# configured perception (perception=rgbd): python -m lfd stage=online scene=cloud scene.path=view.pcd perception=rgbd
name: cloud
path: ???
# a ROS 2 bag's sensor_msgs/PointCloud2 or depth Image topic (null: its first cloud, else its first depth image)
topic: null
# the frame of the file's points: camera (optical: z forward, x right, y down; placed by camera.position and
# camera.target) | robot | tf (a bag's cloud, placed by the bag's /tf_static and /tf from base_frame)
frame: camera
base_frame: base_link
# multiplies the file's coordinates to give metres (0.001 for millimetres)
scale: 1.0
camera: ${camera}
perception: ${perception}
# boxes the demonstrations never saw, which the executor avoids (null: none)
obstacles: null
