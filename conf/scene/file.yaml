# lfd 0.1's name of scene=files (kept so that old commands and sweeps still run).
defaults:
  - files
# boxes the demonstrations never saw, avoided by the executor: [{name, position: [x, y, z], size: [sx, sy, sz], yaw_deg}]
obstacles: []
