"""lfd built-in plugin ``lfd_sklearn``: ``gmm=sklearn`` (scikit-learn's GaussianMixture).

scikit-learn itself is imported only when a mixture is fitted.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``("gmm", "sklearn", SklearnGMM)``."""
    from lfd_sklearn.gmm import SklearnGMM

    registry.add("gmm", "sklearn", SklearnGMM)
