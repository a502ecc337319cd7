# gmm=numpy: lfd's own EM in numpy (full covariances; initial mixture from slices of equal progress, see init)
name: numpy
# K; auto: 20, or 3 per monotone stretch of a motion with more strokes (a grating of 20 strokes: 123);
# bic: the K in n_components_range with the smallest Bayesian information criterion
n_components: auto
n_components_range: [4, 30]
# smallest variance in any direction of a covariance (eigenvalue floor; keeps EM monotone)
reg_covar: 1.0e-06
max_iter: 200
# stop when the mean log-likelihood per sample changes by less than this
tol: 1.0e-04
# motion (K consecutive slices of equal progress: half time, half distance travelled) |
# time (K equal slices along t, as pbdlib) | random (random samples as initial means)
init: motion
random_state: ${seed}
# EM on every k-th sample when there are more than this (null: every sample)
max_samples: 2000
