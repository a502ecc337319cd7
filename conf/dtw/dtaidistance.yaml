# DTW with dtaidistance's C library (pip install 'lfd[dtaidistance]').
name: dtaidistance
# local cost: squared (distances square-rooted) | absolute
cost: squared
# dtaidistance's OpenMP loop over pairs
parallel: true
# exact pruning by the Euclidean upper bound (same distances, fewer cells)
use_pruning: true
