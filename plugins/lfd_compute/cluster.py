"""``compute=dask``: the same blocks as tasks on a Dask distributed cluster.

Dask is an optional extra (``pip install lfd[dask]``) imported only inside
:meth:`DaskCompute.pairwise`. The series are scattered to the workers once;
each block is one task that calls the configured DTW backend there, so the
backend's plugin package must be installed in the workers' environment too.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from lfd.errors import StageUnavailableError
from lfd.params import Interval
from lfd.stages import DTW, Compute
from lfd_compute.blocks import as_series, block_distances, iter_blocks, place_block


def import_distributed() -> ModuleType:
    """``distributed``, or a :class:`StageUnavailableError` naming the extra to install."""
    try:
        import distributed
    except ImportError as exc:
        raise StageUnavailableError(
            "compute=dask needs Dask distributed: expected the 'distributed' package to be importable, "
            f"received {type(exc).__name__}: {exc}. Install the extra with `pip install lfd[dask]`, "
            "or choose compute=local."
        ) from exc
    return distributed


class DaskCompute(Compute):
    """Blockwise ``dtw.pairwise(series)`` on a Dask cluster.

    Parameters
    ----------
    address : str or None
        Scheduler address such as ``tcp://10.0.0.5:8786``. Empty or null starts a
        temporary ``LocalCluster`` on this machine for the call.
    n_workers, threads_per_worker : int
        Size of that local cluster (ignored with an address).
    processes : bool
        Local cluster workers as processes (True) or threads in this process.
    block_size : int
        Series per block side: one task per block of the upper triangle.
    timeout : float
        Seconds to wait for the scheduler at ``address``.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "address": [str, None],
        "n_workers": [Interval(int, 1, None)],
        "threads_per_worker": [Interval(int, 1, None)],
        "processes": [bool],
        "block_size": [Interval(int, 1, None)],
        "timeout": [Interval(float, 0, None, closed="neither")],
    }

    def __init__(
        self,
        address: str | None = None,
        n_workers: int = 2,
        threads_per_worker: int = 1,
        processes: bool = True,
        block_size: int = 64,
        timeout: float = 30.0,
    ) -> None:
        self.address = address
        self.n_workers = n_workers
        self.threads_per_worker = threads_per_worker
        self.processes = processes
        self.block_size = block_size
        self.timeout = timeout

    def pairwise(
        self, dtw: DTW, series: Sequence[np.ndarray], progress: Callable[[int, int], None] | None = None
    ) -> np.ndarray:
        """Same result as ``dtw.pairwise(series)``, (N, N, D); ``progress(done, total)`` as blocks finish."""
        self.validate_params()
        distributed = import_distributed()
        arrays, dims = as_series(series)
        out = np.zeros((len(arrays), len(arrays), dims))
        blocks = iter_blocks(len(arrays), self.block_size)
        with self._client(distributed) as client:
            remote = client.scatter(arrays)  # each series travels once, whatever the number of blocks
            remote_dtw = self._scatter_dtw(client, dtw)
            futures = {
                client.submit(block_distances, remote_dtw, remote[r0:r1], remote[c0:c1], r0 == c0, pure=False): (
                    r0,
                    r1,
                    c0,
                    c1,
                )
                for r0, r1, c0, c1 in blocks
            }
            for done, future in enumerate(distributed.as_completed(futures, loop=client.loop), 1):
                place_block(out, futures[future], future.result(), dtw)
                future.release()  # the worker may drop the block now
                if progress is not None:
                    progress(done, len(blocks))
        return out

    @contextmanager
    def _client(self, distributed: ModuleType) -> Iterator[Any]:
        if not self.address:
            # dashboard_address=":0": a free port, so that two clusters never fight over 8787
            with (
                distributed.LocalCluster(
                    n_workers=self.n_workers,
                    threads_per_worker=self.threads_per_worker,
                    processes=self.processes,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                ) as cluster,
                distributed.Client(cluster, set_as_default=False) as client,
            ):
                yield client
            return
        try:
            client = distributed.Client(self.address, timeout=self.timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise StageUnavailableError(
                f"compute=dask cannot reach the Dask scheduler at {self.address!r}: expected a running "
                f"scheduler within {self.timeout:g} s, received {type(exc).__name__}: {exc}. Start one "
                "(`dask scheduler`, then `dask worker <address>` on each machine), fix compute.address, "
                "or set compute.address=null for a local cluster."
            ) from exc
        with client:
            yield client

    @staticmethod
    def _scatter_dtw(client: Any, dtw: DTW) -> Any:
        cls = type(dtw)
        try:
            return client.scatter(dtw)
        except Exception as exc:  # distributed re-raises a worker's unpickling error as a bare Exception
            raise StageUnavailableError(
                f"compute=dask cannot send the DTW backend {cls.__name__} (module {cls.__module__!r}) to the "
                f"workers: expected its class to be importable there, received {type(exc).__name__}: {exc}. "
                "Install the package that provides it in the workers' environment (the same `pip install` "
                "as on this machine), or choose compute=local."
            ) from exc
