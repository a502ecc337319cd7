# High-level learning (paper section 3.2): object labels from gripper events,
# gripper status mapped onto the learned trajectory, ordered actions.
name: gripper
grasp_tolerance_m: 0.05     # max distance gripper -> picked object's box at a grasp
place_tolerance_m: 0.15     # max distance release point -> place object's box
orientation_weight_m: 0.02  # metres per radian of orientation in the event mapping (weak term)
