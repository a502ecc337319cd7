"""lfd built-in plugin ``lfd_tslearn``: the ``tslearn`` DTW backend (``dtw=tslearn``).

Registration is cheap: tslearn is imported only when a distance is first computed.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register :class:`lfd_tslearn.stage.TslearnDTW` as ``dtw=tslearn``."""
    from lfd_tslearn.stage import TslearnDTW

    registry.add("dtw", "tslearn", TslearnDTW)
