"""lfd built-in plugin ``lfd_numpy_gmm``: ``gmm=numpy``, EM written in numpy (no extra dependency)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``("gmm", "numpy", NumpyGMM)``."""
    from lfd_numpy_gmm.em import NumpyGMM

    registry.add("gmm", "numpy", NumpyGMM)
