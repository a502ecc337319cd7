"""lfd built-in plugin: the ``files`` source (datasets on disk) and the ``synthetic`` source.

Registration imports only numpy and lfd's core; scipy (``.mat`` files) loads on first use.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``source=files`` and ``source=synthetic``."""
    from lfd_files.source import FilesSource
    from lfd_files.synthetic import SyntheticSource

    registry.add("source", "files", FilesSource)
    registry.add("source", "synthetic", SyntheticSource)
