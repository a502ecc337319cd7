name: dask
address: null
n_workers: 2
threads_per_worker: 1
processes: true
block_size: 64
timeout: 30.0
