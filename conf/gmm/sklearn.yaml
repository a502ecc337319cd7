# gmm=sklearn: sklearn.mixture.GaussianMixture, covariance_type="full"
name: sklearn
# K, or "bic" to choose K in n_components_range by the Bayesian information criterion
n_components: 20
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
