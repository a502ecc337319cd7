# DTW with tslearn.metrics (pip install 'lfd[tslearn]').
name: tslearn
# local cost: squared (distances square-rooted) | absolute
cost: squared
