# live=none: no live stream (the run log run.mcap is written in every case)
name: none
