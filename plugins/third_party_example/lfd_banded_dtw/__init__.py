"""Example third-party lfd plugin: ``dtw=banded`` (Sakoe-Chiba band, numpy).

lfd finds this module through the ``lfd`` entry point declared in this
package's pyproject.toml, calls :func:`lfd_register`, and derives the config
option ``dtw=banded`` (keys ``cost`` and ``window``) from the constructor.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``dtw=banded``."""
    from lfd_banded_dtw.banded import BandedDTW

    registry.add("dtw", "banded", BandedDTW)
