# lfd's primary config: one defaults line per slot, then the run's own keys.
# Every slot is a folder of conf/, every implementation a file in it.
defaults:
  - lfd_schema          # typed top-level keys (lfd/app/config.py)
  - source: sim         # where demonstrations come from: sim | files | mcap | lerobot | synthetic
  - dtw: numba          # DTW backend: numba | dtaidistance | tslearn
  - compute: local      # where the distance matrices are computed: local | dask
  - selector: paper     # demonstration selection (paper eq. 1-2)
  - gmm: numpy          # EM backend: numpy (own EM, motion-sliced init) | sklearn | riemannian | tpgmm
  - segmenter: gripper  # high-level learning (paper section 3.2)
  - perception: truth   # objects from the camera: truth (the simulator's) | rgbd (depth image or point cloud)
  - scene: sim          # perception of the scene in the online phase: sim | files | cloud
  - executor: pybullet  # preview and execution: pybullet | dryrun
  - confirm: auto       # the human's green light: auto | ask | console | yes | no
  - live: none          # stream the running flow: none | foxglove (foxglove-sdk's WebSocket server)
  - _self_

# acquire | learn | online | all (the default: the whole flow) | library | correct | export
stage: all
# one seed for every random part of a run
seed: 0
# the name the learned task is stored under in the Task Robot Library; null: derived from the
# source (sim and the recordings store -> assembly, source.path -> its stem, e.g. pouring)
task: null
# the paper's figures in the run directory; figures=false writes none (figures=true: the defaults below)
figures:
  enabled: true
  format: png               # png | svg | pdf
# samples of the learned (GMR) trajectory: 2 .. 100000
n_points: 400
# the console shows only warnings, errors and the final report (also: python -m lfd -q)
quiet: false

paths:
  # persists across runs; set LFD_HOME to move it
  root: ${oc.env:LFD_HOME,outputs/store}
  recordings: ${paths.root}/recordings
  library: ${paths.root}/library.sqlite

# The simulated teaching cell, said once: source=sim, scene=sim and executor=pybullet interpolate it.
cell:
  robot: ur10               # ur10 | ur5 | kuka_iiwa
  table_height: 0.75        # metres, the table top in the world frame
  objects:                  # world frame: x from the torso to the table, y to the robot's left
    A: {size: [0.06, 0.06, 0.06], position: [0.65, 0.30], yaw_deg: 0.0, mass: 0.2}
    B: {size: [0.08, 0.08, 0.06], position: [0.65, -0.30], yaw_deg: 0.0, mass: 0.3}
    C: {size: [0.12, 0.12, 0.06], position: [0.75, 0.0], yaw_deg: 0.0, mass: 1.0}

# The depth camera over the table (the paper's Kinect): the simulated cell renders it when perception=rgbd;
# scene=cloud places a file's camera-frame points with it. Robot (world) frame, metres.
camera:
  position: [0.62, 0.0, 1.85]   # about 1.1 m above the table top, a little behind the boxes
  target: [0.72, 0.0, 0.75]
  width: 640
  height: 480
  fov_deg: 43.0                 # vertical field of view, square pixels (about 55 degrees horizontal)
  noise: kinect                 # kinect (Nguyen et al. 2012 axial noise, disparity quantisation, edge dropouts) | none
  near: 0.4
  far: 4.0

# stage=library: list | show | delete | activate, with library.task and library.version
# (activate: the version that matching in stage=online uses for that task)
library:
  action: list
  task: null
  version: null

# stage=correct: show one action of one arm again; lfd refits only that part and stores a new version
correct:
  arm: null         # left | right
  action: null      # approach | grasp | carry | release | retreat (the arm's first), or an index in the task's actions
  version: null     # the task version to correct; null: the one stage=online uses
  path: null        # a recording of the correction (what source=files or source=mcap reads); null: source=sim records it
  blend_s: 0.5      # seconds of cross-fade into the neighbouring actions at each end

# stage=export: a stored task (library.task, library.version: default the newest) or the recordings (lerobot)
export:
  format: csv       # csv (CSV + npy + JSON) | ros2 (a bag folder) | urscript (one program per arm) | lerobot
  path: null        # the folder written into; null: <run directory>/export
  overwrite: false  # true: replace an earlier export there (the old one stays whole if this one fails)
  frame: world      # frame_id of the exported poses (ros2)
  rate_hz: 25.0     # points per second of the exported joint trajectory (ros2)
  start: null       # robot programs (ros2, urscript) start here: {left: [rad, ...], right: [...]}; null: the cell's home
  controller: cb3   # cb3 (servoj at 125 Hz) | e-series (500 Hz)
  speed_scale: 0.5  # the share of the joint velocity and acceleration limits the approach and the retiming plan at
  retime: true      # slow the previewed plan to those limits; false: the preview's timing (refused if too fast)
  fps: null         # LeRobot frames per second; null: the recordings' rate
  urscript:
    motion: movel   # movel (the previewed plan's tool poses) | servoj (its joints, streamed at the controller's rate)
    gripper_output: 0
    speed: 0.25
    acceleration: 0.5
    blend_m: 0.005
    step_m: 0.01
    dwell_s: 0.4
    lookahead_s: 0.1  # servoj lookahead_time
    gain: 300         # servoj gain

hydra:
  run:
    dir: outputs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: outputs/sweeps/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  help:
    app_name: lfd
    header: |
      lfd: robot learning of object-manipulation tasks from several human demonstrations.

      Usage: python -m lfd [stage=acquire|learn|online|all|library|correct|export] [GROUP=OPTION ...] [key=value ...]
      Correct one action: python -m lfd stage=correct correct.arm=left correct.action=carry
      Sweeps: python -m lfd -m dtw=numba,dtaidistance gmm.n_components=3,5,8
    footer: |
      Each run writes .hydra/, summary.json, run.mcap (open it in Foxglove) and figures
      into its run directory. Recordings and the task library persist under paths.root.
