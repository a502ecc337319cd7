# lfd recording files and ROS 2 bags (MCAP or sqlite3 storage) as ROS users record them: one .mcap or
# .db3 file, a bag folder (with metadata.yaml; a split bag is one recording), or a folder searched for both.
# Defaults to the recordings store, so `source=mcap stage=learn` learns from what was acquired.
name: mcap
path: ${paths.recordings}
pattern: "*"                  # glob of the bags/files to read inside a folder, relative to it ("*": all)
time: header                  # header (header.stamp) | log (the MCAP log time)
base_frame: null              # the frame both arms end up in (through /tf); null: the left arm's frame
# Per arm. pose_topic: geometry_msgs/PoseStamped | PoseWithCovarianceStamped | TransformStamped |
# nav_msgs/Odometry | tf2_msgs/TFMessage (/tf: set parent_frame and child_frame, e.g. base_link and tool0).
# gripper_topic: std_msgs/Bool | sensor_msgs/JointState (gripper_joint) | control_msgs/GripperCommand;
# gripping at or below gripper_threshold. null topics are not read; every other topic must be in the bag.
left:
  pose_topic: /left/ee_pose
  parent_frame: null
  child_frame: null
  gripper_topic: /left/gripper
  gripper_joint: null
  gripper_threshold: 0.01
  joint_prefix: left_
right:
  pose_topic: /right/ee_pose
  parent_frame: null
  child_frame: null
  gripper_topic: /right/gripper
  gripper_joint: null
  gripper_threshold: 0.01
  joint_prefix: right_
joint_states_topic: null      # sensor_msgs/JointState, split per arm by joint_prefix
objects_topic: null           # vision_msgs/Detection3DArray | std_msgs/String (JSON [{name, pose, size}])
objects: null                 # a sidecar file of objects (JSON/YAML); wins over cloud_topic; null: cloud_topic, else
                              # <bag>.objects.yaml beside the bag, if any
# sensor_msgs/PointCloud2 (or depth Image, with the bag's CameraInfo) topic: each bag's objects are those the
# configured perception (perception=rgbd) finds in its first message, placed in base_frame by the bag's /tf_static
# and /tf (null: not read; not together with objects_topic)
cloud_topic: null
perception: ${perception}
# lfd 0.1's names, deprecated (removed in lfd 0.3.0: use source.left.pose_topic, ...):
# "" = not set (source.left / source.right decide); set, they win and warn
left_pose_topic: ""
right_pose_topic: ""
left_gripper_topic: ""
right_gripper_topic: ""
left_joint_prefix: ""
right_joint_prefix: ""
