# Deterministic synthetic pick-and-place demonstrations (plugins/lfd_files/synthetic.py).
name: synthetic
n_recordings: 6
n_samples: 300            # mean length; each recording has 0.75-1.25 times as many samples
arms: [left]              # left and/or right
noise: 0.002              # metres (Gaussian, also on the quaternion components)
n_outliers: 1             # recordings with a big detour, marked meta.outlier
seed: ${seed}
rate_hz: 100.0
