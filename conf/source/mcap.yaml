# lfd recording files and ROS 2 bags (MCAP): one file or a folder of them.
# Defaults to the recordings store, so `source=mcap stage=learn` learns from what was acquired.
name: mcap
path: ${paths.recordings}
# ROS 2 bags only (lfd recording files ignore these). A topic set to null is not read;
# every other topic must be in the bag.
left_pose_topic: /left/ee_pose          # geometry_msgs/msg/PoseStamped
right_pose_topic: /right/ee_pose        # geometry_msgs/msg/PoseStamped
joint_states_topic: null                # sensor_msgs/msg/JointState, split per arm by name prefix
left_joint_prefix: left_
right_joint_prefix: right_
left_gripper_topic: /left/gripper       # std_msgs/msg/Bool (true = gripping)
right_gripper_topic: /right/gripper     # std_msgs/msg/Bool
objects_topic: null                     # std_msgs/msg/String: JSON [{name, pose, size}]
