name: paper
# "all": x, y, z and the quaternion (the paper); "position": x, y, z only (the original method)
dims: all
# how many demonstrations to keep: the reference and its k - 1 nearest (2: the paper's method), all, or auto
# (those whose DTW distance to the reference is within median + 3 robust deviations of the others')
k: 2
