# The simulated camera's view of the table for the online phase: the default boxes,
# each moved by up to displacement_m and turned by up to rotation_deg (seeded), plus camera noise.
name: sim
displacement_m: 0.0
rotation_deg: 0.0
perception_noise_m: 0.002
perception_noise_deg: 1.0
seed: ${seed}
table_height: ${cell.table_height}
objects: ${cell.objects}
# boxes the demonstrations never saw, which the executor avoids (null: none), e.g.
# scene.obstacles=[{name:post,position:[0.69,0.16,0.85],size:[0.05,0.05,0.2],yaw_deg:0}]
obstacles: null
# the perception that finds the boxes (perception=truth: the boxes as they are, plus the noise above;
# perception=rgbd: found in the simulated depth camera's view, camera.*)
perception: ${perception}
camera: ${camera}
