# Simulated kinesthetic teaching (pybullet): n_teachers teachers each perform the assembly once.
# Arm model: ur10 (the paper's arm, URDF from example-robot-data); falls back to kuka_iiwa
# (pybullet_data) with a warning when example-robot-data is missing. Also: ur5, kuka_iiwa.
name: sim
n_teachers: 5
rate_hz: 125.0              # the UR controller's rate
robot: ur10
gui: false                  # true opens the pybullet GUI (needs a display), else DIRECT
mistake_probability: 0.3    # chance a teacher makes one mistake (detour, regrasp, overshoot, jerky)
perception_noise_m: 0.002   # camera noise (std) on object positions and sizes
perception_noise_deg: 1.0   # camera noise (std) on object orientations
physics_substeps: 2         # physics steps per recorded sample (250 Hz physics at 125 Hz)
seed: ${seed}
table_height: 0.75
objects:                    # world frame: x from the torso to the table, y to the robot's left
  A: {size: [0.06, 0.06, 0.06], position: [0.65, 0.30], yaw_deg: 0.0, mass: 0.2}
  B: {size: [0.08, 0.08, 0.06], position: [0.65, -0.30], yaw_deg: 0.0, mass: 0.3}
  C: {size: [0.12, 0.12, 0.06], position: [0.75, 0.0], yaw_deg: 0.0, mass: 1.0}
