name: paper
# "all": x, y, z and the quaternion (the paper); "position": x, y, z only (the original method)
dims: all
