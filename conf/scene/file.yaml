# lfd 0.1's name of scene=files (kept so that old commands and sweeps still run).
defaults:
  - files
