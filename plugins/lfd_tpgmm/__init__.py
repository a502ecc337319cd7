"""lfd built-in plugin ``lfd_tpgmm``: ``gmm=tpgmm``, a task-parameterised GMM (Calinon's TP-GMM, as pbdlib)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``("gmm", "tpgmm", TaskParameterisedGMM)``."""
    from lfd_tpgmm.em import TaskParameterisedGMM

    registry.add("gmm", "tpgmm", TaskParameterisedGMM)
