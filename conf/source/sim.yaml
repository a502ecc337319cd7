# Simulated kinesthetic teaching (pybullet): n_teachers teachers each perform the assembly once.
# Arm model: ur10 (the paper's arm, URDF from example-robot-data); falls back to kuka_iiwa
# (pybullet_data) with a warning when example-robot-data is missing. Also: ur5, kuka_iiwa.
name: sim
n_teachers: 5
rate_hz: 125.0              # the UR controller's rate
robot: ${cell.robot}
gui: false                  # true opens the pybullet GUI (needs a display), else DIRECT
mistake_probability: 0.3    # chance a teacher makes one mistake (detour, regrasp, overshoot, jerky)
perception_noise_m: 0.002   # camera noise (std) on object positions and sizes
perception_noise_deg: 1.0   # camera noise (std) on object orientations
physics_substeps: 2         # physics steps per recorded sample (250 Hz physics at 125 Hz)
seed: ${seed}
table_height: ${cell.table_height}
objects: ${cell.objects}
# the perception that records the boxes at each recording's start (perception=truth: as they are, plus
# the noise above; perception=rgbd: found in the simulated depth camera's view, camera.*)
perception: ${perception}
camera: ${camera}
