"""lfd built-in plugin ``lfd_compute``: where the (N, N, D) DTW matrices are computed.

- ``compute=local`` (:class:`~lfd_compute.local.LocalCompute`, the default):
  memory-bounded blocks over the upper triangle on this machine.
- ``compute=dask`` (:class:`~lfd_compute.cluster.DaskCompute`, ``pip install lfd[dask]``):
  the same blocks as tasks on a Dask distributed cluster.
- :class:`~lfd_compute.progress.ProgressBar`: an ``lfd_progress`` observer for terminals (tqdm);
  this module registers one, so every long step (DTW blocks, EM, acquisition, preview,
  execution) draws a bar with its rate and time left on a terminal (and stays silent in logs and pipes).
- :func:`~lfd_compute.blocks.iter_blocks`, :func:`~lfd_compute.blocks.partial_similarity`,
  :func:`~lfd_compute.blocks.blockwise_similarity`: blockwise computation and reduction.

Dask is imported only when ``DaskCompute.pairwise`` runs, so registration stays cheap.
"""

from lfd import hookimpl
from lfd_compute.blocks import blockwise_similarity, iter_blocks, partial_similarity
from lfd_compute.progress import ProgressBar

__all__ = ["ProgressBar", "iter_blocks", "partial_similarity", "blockwise_similarity"]

_BAR = ProgressBar()


@hookimpl
def lfd_register(registry):
    """Register ``compute=local`` and ``compute=dask``."""
    from lfd_compute.cluster import DaskCompute
    from lfd_compute.local import LocalCompute

    registry.add("compute", "local", LocalCompute)
    registry.add("compute", "dask", DaskCompute)


@hookimpl
def lfd_progress(task: str, done: int, total: int) -> None:
    """Draw the progress of a blockwise computation on stderr when it is a terminal."""
    _BAR.lfd_progress(task=task, done=done, total=total)
