# lfd 0.1's name of scene=files: old commands and sweeps still run, with a DeprecationWarning (removed in lfd 0.3.0).
defaults:
  - files
