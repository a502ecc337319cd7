"""Pure numpy maths: Gaussian mixtures (:mod:`.gaussian`), GMR (:mod:`.gmr`), reference DTW (:mod:`.dtw`).

Nothing here imports lfd beyond :mod:`lfd.types` and :mod:`lfd.errors`; plugins may import it.
"""
