"""lfd built-in plugin ``lfd_numba``: the ``numba`` DTW backend (``dtw=numba``).

Registration is cheap: numba is imported only when a distance is first computed.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register :class:`lfd_numba.stage.NumbaDTW` as ``dtw=numba``."""
    from lfd_numba.stage import NumbaDTW

    registry.add("dtw", "numba", NumbaDTW)
