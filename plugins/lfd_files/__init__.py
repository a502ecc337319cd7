"""lfd built-in plugin: the ``files`` source (datasets on disk) and the ``synthetic`` source.

Registration imports only numpy and lfd's core; scipy (``.mat`` files) loads on first use.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``source=files``, ``source=synthetic`` and ``scene=files`` (``scene=file``: lfd 0.1's name)."""
    from lfd_files.scene import FileScene, OldNameFileScene
    from lfd_files.source import FilesSource
    from lfd_files.synthetic import SyntheticSource

    registry.add("source", "files", FilesSource)
    registry.add("source", "synthetic", SyntheticSource)
    registry.add("scene", "files", FileScene)
    registry.add("scene", "file", OldNameFileScene)  # deprecated, removed in lfd 0.3.0
