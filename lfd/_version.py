"""lfd's version and its release policy, in a module of its own: every layer may import it.

It imports nothing of ``lfd``, so that importing it does not import ``lfd``'s API.

The policy (CHANGELOG.md): a name, option or hook that is replaced keeps working for one minor
release and says so with a :class:`DeprecationWarning` that names its replacement and
:data:`REMOVED_IN`, the release that removes it. Data that an earlier lfd wrote (task
libraries, recordings) is always read; it is migrated, never refused for its age.
"""

import warnings

__all__ = ["__version__", "REMOVED_IN", "deprecated"]

__version__ = "0.2.0"

#: the release that removes what 0.2.0 deprecates
REMOVED_IN = "0.3.0"


def deprecated(old: str, new: str, *, stacklevel: int = 2) -> None:
    """Warn (:class:`DeprecationWarning`) that ``old`` is deprecated in favour of ``new``.

    ``stacklevel`` counts from the caller of :func:`deprecated`, as :func:`warnings.warn`'s does
    from its own caller: 2 (the default) points at whoever called the deprecated function.
    """
    warnings.warn(
        f"{old} is deprecated since lfd 0.2.0 and will be removed in lfd {REMOVED_IN}: use {new}.",
        DeprecationWarning,
        stacklevel=stacklevel + 1,
    )
