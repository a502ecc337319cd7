"""lfd built-in plugin `lfd_pybullet` (placeholder: registers nothing yet)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register this plugin's stage implementations."""
