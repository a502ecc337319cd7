name: paper
# "all": x, y, z and the quaternion (the paper); "position": x, y, z only (the original method)
dims: all
k: 2             # how many demonstrations to keep: the reference and its k - 1 nearest (2: the paper), or all
