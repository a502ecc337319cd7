# gmm=sklearn: sklearn.mixture.GaussianMixture, covariance_type="full"
name: sklearn
# K; auto: 20, or 3 per monotone stretch of a motion with more strokes (a grating of 20 strokes: 123);
# bic: the K in n_components_range with the smallest Bayesian information criterion
n_components: auto
n_components_range: [4, 30]
# added to the diagonal of every covariance after each M-step (keeps them positive definite)
reg_covar: 1.0e-06
max_iter: 200
# stop when the lower bound per sample changes by less than this
tol: 1.0e-04
# initialisations tried, the best kept (ignored by init=time)
n_init: 1
# kmeans | k-means++ | random | random_from_data | time (K equal slices along t, as pbdlib)
init: kmeans
random_state: ${seed}
# EM on every k-th sample when there are more than this (null: every sample)
max_samples: 2000
