# The learned task played on the simulated dual-arm cell (pybullet): preview in its
# own DIRECT client (frames for the animation), execution in a second client.
name: pybullet
# lfd 0.1's place of the green light, deprecated (warns; removed in lfd 0.3.0): use the top-level
# confirm=auto|ask|console|yes|no (null: that one decides)
confirm: null
adapt: true               # follow the perceived objects (false: plain replay, the paper)
pin_action_points: true   # with adapt: put grasp/release points at the demonstrated gripper offsets
hold_fraction: 0.3        # share of a segment rigidly attached to its action point's object
size_tolerance_m: 0.01    # which perceived box is which task object (by size)
robot: ${cell.robot}      # the teaching cell's arm model (cell.robot)
gui: false                # true shows the execution in the pybullet GUI (needs a display)
render: true              # preview frames for the animation (rendered in the background: the checks come first)
overlays: true            # time, phase per arm, predicted outcome and the planned path drawn on the frames
fps: 5.0                  # frames and tracks per simulated second
width: 640                # preview frames, pixels
height: 480
physics_substeps: 2       # physics steps per 125 Hz controller tick
dwell_s: 0.4              # wait at each action point before switching the vacuum
settle_s: 0.5             # simulated seconds after the last arm, before the checks
clearance_m: 0.05         # kept from every obstacle (scene.obstacles) while moving; retreated = this far from every box
avoid: true               # bend the path around scene.obstacles (false: play it as learned; no_collision is still checked)
max_deviation_m: 0.3      # the farthest the path may move to get around an obstacle
planner: auto             # band (bend the tool path) | ompl (OMPL plans, the plan extra) | auto: band, OMPL where it fails
planning_time_s: 1.0      # OMPL's budget per planned part, seconds
max_tilt_deg: 30.0        # a held box stays within this of how it was grasped while a plan moves it (180: any)
table_height: ${cell.table_height}
