# gmm=riemannian: GMM and GMR on [t, position] x unit quaternion (R^4 x S^3), as pbdlib and riepybdlib:
# means on the manifold, covariances in their tangent spaces, orientation error as a rotation angle
name: riemannian
# K; auto: 20, or 3 per monotone stretch of a motion with more strokes; bic: the K in n_components_range
# with the smallest Bayesian information criterion
n_components: auto
n_components_range: [4, 30]
# smallest variance in any tangent direction (m^2, s^2, rad^2; eigenvalue floor)
reg_covar: 1.0e-06
max_iter: 100
# stop when the mean log-likelihood per sample changes by less than this
tol: 1.0e-04
random_state: ${seed}
# EM on every k-th sample when there are more than this (null: every sample)
max_samples: 2000
