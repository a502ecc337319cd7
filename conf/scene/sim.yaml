# The simulated camera's view of the table for the online phase: the default boxes,
# each moved by up to displacement_m and turned by up to rotation_deg (seeded), plus camera noise.
name: sim
displacement_m: 0.0
rotation_deg: 0.0
perception_noise_m: 0.002
perception_noise_deg: 1.0
seed: ${seed}
table_height: 0.75
objects:
  A: {size: [0.06, 0.06, 0.06], position: [0.65, 0.30], yaw_deg: 0.0, mass: 0.2}
  B: {size: [0.08, 0.08, 0.06], position: [0.65, -0.30], yaw_deg: 0.0, mass: 0.3}
  C: {size: [0.12, 0.12, 0.06], position: [0.75, 0.0], yaw_deg: 0.0, mass: 1.0}
