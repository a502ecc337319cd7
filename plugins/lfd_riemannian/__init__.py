"""lfd built-in plugin ``lfd_riemannian``: ``gmm=riemannian``, EM and GMR on R^4 x S^3 (no extra dependency)."""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``("gmm", "riemannian", RiemannianGMM)``."""
    from lfd_riemannian.em import RiemannianGMM

    registry.add("gmm", "riemannian", RiemannianGMM)
