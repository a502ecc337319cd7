# The perceived scene read from a file (scene=files, like source=files): JSON ({"objects": [{name, pose, size}, ...]})
# or an lfd recording (MCAP). scene=file is lfd 0.1's name of this option (deprecated, removed in lfd 0.3.0).
name: files
path: ???
# boxes the demonstrations never saw, which the executor avoids (null: none), e.g.
# scene.obstacles=[{name:post,position:[0.69,0.16,0.85],size:[0.05,0.05,0.2],yaw_deg:0}]
obstacles: null
