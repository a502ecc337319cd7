"""The stages that are not the run's flow: ``stage=library`` (:mod:`.library`), ``stage=export`` (:mod:`.export`)
and ``stage=correct`` (:mod:`.correct`)."""
