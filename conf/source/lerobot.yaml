# A LeRobot dataset (v3.0 layout: meta/info.json, meta/episodes, data/chunk-*/file-*.parquet), one recording per episode.
# observation.state names each arm's pose and gripper (left.x ... left.qw, left.gripper), as lfd exports it,
# or state_names maps the dataset's names to those.
name: lerobot
path: ???
objects: null       # a sidecar file of the objects (JSON/YAML); null: <dataset>.objects.yaml beside it, or objects.yaml inside
state_names: null   # {name in the dataset: lfd name}, e.g. {ee_x: left.x, ...}, or a list of lfd names, one per dimension
gripper_threshold: 0.5  # gripping while the gripper value is above it (lfd's exports: 1.0 and 0.0) ...
gripper_closed: above   # ... or below it (below: a dataset whose gripper reads 1 when open)
