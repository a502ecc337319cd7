"""The offline learning phase as functions: the learning of every arm (:mod:`.arms`: ``learn_arms``),
pose preparation, the GMM estimator base, conditioning on a start, task assembly."""
