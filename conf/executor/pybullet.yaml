# The learned task played on the simulated dual-arm cell (pybullet): preview in its
# own DIRECT client (frames for the animation), execution in a second client.
name: pybullet
# The human's green light, read by the online flow (not by the executor):
# auto = ask on a terminal, accept in a non-interactive run (so `python -m lfd`
# completes in CI); ask = insist on a terminal; yes | no = decided in advance.
confirm: auto
adapt: true               # follow the perceived objects (false: plain replay, the paper)
pin_action_points: true   # with adapt: put grasp/release points at the demonstrated gripper offsets
hold_fraction: 0.3        # share of a segment rigidly attached to its action point's object
size_tolerance_m: 0.01    # which perceived box is which task object (by size)
robot: ur10               # ur10 | ur5 | kuka_iiwa (must match the teaching cell)
gui: false                # true shows the execution in the pybullet GUI (needs a display)
render: true              # preview frames for the animation
fps: 5.0                  # frames and tracks per simulated second
width: 240
height: 180
physics_substeps: 2       # physics steps per 125 Hz controller tick
dwell_s: 0.4              # wait at each action point before switching the vacuum
settle_s: 0.5             # simulated seconds after the last arm, before the checks
clearance_m: 0.05         # an arm has retreated when this far from every box
table_height: 0.75
