# lfd/app/sweep.py: run and sweep folders checked before the jobs; a sweep ends with a table of its jobs
# (overrides, exit status, RMSE per arm, task version) and exits non-zero when a job failed.
lfd:
  _target_: lfd.app.sweep.LfdCallback
