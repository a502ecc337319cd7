# The perceived scene read from a file: JSON ({"objects": [{name, pose, size}, ...]}) or an lfd recording (MCAP)
name: file
path: ???
