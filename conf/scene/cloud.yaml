# The online scene from a point-cloud file (.pcd ascii/binary/binary_compressed, .ply), seen through the
# configured perception (perception=rgbd): python -m lfd stage=online scene=cloud scene.path=view.pcd perception=rgbd
name: cloud
path: ???
# the frame of the file's points: camera (optical: z forward, x right, y down; placed by camera.position and
# camera.target) | robot
frame: camera
# multiplies the file's coordinates to give metres (0.001 for millimetres)
scale: 1.0
camera: ${camera}
perception: ${perception}
# boxes the demonstrations never saw, which the executor avoids (null: none)
obstacles: null
