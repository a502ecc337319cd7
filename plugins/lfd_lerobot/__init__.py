"""lfd built-in plugin: ``source=lerobot`` reads a LeRobot dataset (v3.0 layout) as demonstrations."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``source=lerobot`` (pyarrow is imported only when a dataset is read)."""
    from lfd_lerobot.source import LerobotSource

    registry.add("source", "lerobot", LerobotSource)
