# Recordings read from files on disk (plugins/lfd_files/source.py: FilesSource).
name: files
path: ???                 # a data file, or a folder of them (required)
format: auto              # auto | robottasks9 | baxter_valve | tud_franka | csv | npy
quaternion: auto          # order of the 4 quaternion columns in the file: auto (as named) | xyzw | wxyz
columns: null             # column names in file order, e.g. [t, x, y, z, qw, qx, qy, qz]
units: auto               # position units: auto (layout default) | m | cm | mm
rate_hz: auto             # rate of files without a t column: auto (layout default) or a number
arm: left                 # the arm a single-arm file is loaded as (a CSV arm column overrides it)
pattern: "*"              # glob inside a folder, e.g. "*.csv" or "**/*.npy"
gripper_threshold: 0.05   # metres: a gripper_width below it means gripping
objects: null             # a sidecar file of objects (JSON/YAML); null: <file>.objects.yaml or objects.yaml beside the data
