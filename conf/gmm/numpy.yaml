# gmm=numpy: lfd's own EM in numpy (full covariances; initial mixture from slices of equal progress, see init)
name: numpy
# K, or "bic" to choose K in n_components_range by the Bayesian information criterion
n_components: 20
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
