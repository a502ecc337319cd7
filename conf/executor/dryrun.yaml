# Everything but moving: builds the (adapted) reproduction and predicts the
# outcome kinematically (grasp offsets, placements, retreat, workspace, speed).
name: dryrun
# lfd 0.1's place of the green light, deprecated (warns; removed in lfd 0.3.0): use the top-level
# confirm=auto|ask|console|yes|no (null: that one decides)
confirm: null
adapt: true               # follow the perceived objects (false: plain replay)
pin_action_points: true   # with adapt: put the grasp/release points at the demonstrated gripper offsets
hold_fraction: 0.3        # share of a segment rigidly attached to its action point's object
size_tolerance_m: 0.01    # which perceived object is which task object (by size)
grasp_tolerance_m: 0.01   # gripper to the picked box at the grasp point
place_tolerance_m: 0.02   # predicted placement vs the demonstrated one
clearance_m: 0.05         # kept from every obstacle (scene.obstacles); and from every object after the retreat
max_shift_m: 0.25         # largest deviation from the learned trajectory
max_speed_m_s: 1.5
fps: 10.0                 # rate of the arm and object tracks for the run log
avoid: true               # bend the path around scene.obstacles (false: as learned; no_collision is still checked)
max_deviation_m: 0.3      # the farthest the path may move to get around an obstacle
