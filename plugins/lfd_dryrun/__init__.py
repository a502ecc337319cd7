"""lfd built-in plugin ``lfd_dryrun``: the executor ``dryrun`` (predicts, never moves).

See :mod:`lfd_dryrun.executor`.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``executor=dryrun``."""
    from lfd_dryrun.executor import DryRunExecutor

    registry.add("executor", "dryrun", DryRunExecutor)
