# lfd's primary config: one defaults line per slot, then the run's own keys.
# Every slot is a folder of conf/, every implementation a file in it.
defaults:
  - lfd_schema          # typed top-level keys (lfd/config.py)
  - source: sim         # where demonstrations come from: sim | files | mcap | synthetic
  - dtw: numba          # DTW backend: numba | dtaidistance | tslearn
  - compute: local      # where the distance matrices are computed: local | dask
  - selector: paper     # demonstration selection (paper eq. 1-2)
  - gmm: numpy          # EM backend: numpy (own EM, time-sliced init) | sklearn
  - segmenter: gripper  # high-level learning (paper section 3.2)
  - scene: sim          # perception of the scene in the online phase: sim | file
  - executor: pybullet  # preview and execution: pybullet | dryrun
  - _self_

# acquire | learn | online | all (the default: the whole flow) | library
stage: all
# one seed for every random part of a run
seed: 0
# the name the learned task is stored under in the Task Robot Library
task: assembly
# write the paper's figures (PNG) into the run directory
figures: true
# samples of the learned (GMR) trajectory
n_points: 400

paths:
  # persists across runs; set LFD_HOME to move it
  root: ${oc.env:LFD_HOME,outputs/store}
  recordings: ${paths.root}/recordings
  library: ${paths.root}/library.sqlite

# stage=library: list | show | delete, with library.task and library.version
library:
  action: list
  task: null
  version: null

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

      Usage: python -m lfd [stage=acquire|learn|online|all|library] [GROUP=OPTION ...] [key=value ...]
      Sweeps: python -m lfd -m dtw=numba,dtaidistance gmm.n_components=3,5,8
    footer: |
      Each run writes .hydra/, summary.json, run.mcap (open it in Foxglove) and figures
      into its run directory. Recordings and the task library persist under paths.root.
