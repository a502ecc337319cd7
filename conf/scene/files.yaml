# The perceived scene read from a file (scene=files, like source=files): JSON ({"objects": [{name, pose, size}, ...]})
# or an lfd recording (MCAP). scene=file is lfd 0.1's name of this option.
name: files
path: ???
# boxes the demonstrations never saw, avoided by the executor: [{name, position: [x, y, z], size: [sx, sy, sz], yaw_deg}]
obstacles: []
