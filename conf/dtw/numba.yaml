# Exact DTW compiled with numba: 8 dimensions as vector lanes, strips of 4 rows, pairs in parallel.
name: numba
# local cost: squared (distances square-rooted, as dtaidistance and tslearn) | absolute
cost: squared
