"""lfd built-in plugin: ``source=mcap`` reads lfd recording files and ROS 2 bags (MCAP)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``source=mcap`` (the ROS 2 decoder is imported only when a bag is read)."""
    from lfd_mcap.source import McapSource

    registry.add("source", "mcap", McapSource)
