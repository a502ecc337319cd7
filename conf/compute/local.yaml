name: local
block_size: 64
n_jobs: 1
