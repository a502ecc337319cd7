# A LeRobot dataset (v3.0 layout: meta/info.json, data/chunk-*/file-*.parquet), one recording per episode.
# observation.state names each arm's pose and gripper (left.x ... left.qw, left.gripper), as lfd exports it.
name: lerobot
path: ???
