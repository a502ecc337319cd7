"""lfd built-in plugin ``lfd_dtaidistance``: the ``dtaidistance`` DTW backend (``dtw=dtaidistance``).

Registration is cheap: dtaidistance is imported only when a distance is first computed.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register :class:`lfd_dtaidistance.stage.DtaidistanceDTW` as ``dtw=dtaidistance``."""
    from lfd_dtaidistance.stage import DtaidistanceDTW

    registry.add("dtw", "dtaidistance", DtaidistanceDTW)
