"""The offline learning phase as functions: pose preparation, the GMM estimator base, task assembly."""
