# gmm=tpgmm: task-parameterised GMM (Calinon's TP-GMM, as pbdlib): each demonstration seen from its frames (the
# arm's start, and per grasp the picked and the place object), one EM over all frames; in a new scene the frames'
# Gaussians are multiplied before GMR and the grasps and releases pinned to the objects (lfd.learning.tp)
name: tpgmm
# K; auto: 20, or 3 per monotone stretch of a motion with more strokes; bic: the K in n_components_range
# with the smallest Bayesian information criterion (of the joint likelihood over the frames)
n_components: auto
n_components_range: [4, 30]
# smallest variance in any direction of every frame's covariance (eigenvalue floor)
reg_covar: 1.0e-06
max_iter: 100
# stop when the mean log-likelihood per sample changes by less than this
tol: 1.0e-04
random_state: ${seed}
# EM on every k-th sample when there are more than this (null: every sample)
max_samples: 2000
