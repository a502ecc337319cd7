"""lfd built-in plugin: the ``paper`` selector (eq. 1-2 of the reference paper)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``selector=paper``."""
    from lfd_paper.selector import PaperSelector

    registry.add("selector", "paper", PaperSelector)
