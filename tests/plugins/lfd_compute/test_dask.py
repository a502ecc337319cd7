"""compute=dask on a real LocalCluster (2 worker processes): same result as the single machine."""

from __future__ import annotations

import logging
import sys
import types

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError, StageUnavailableError
from lfd_compute.blocks import iter_blocks
from lfd_compute.cluster import DaskCompute
from lfd_compute.local import LocalCompute

distributed = pytest.importorskip("distributed", reason="compute=dask needs the lfd[dask] extra")


@pytest.fixture(scope="module")
def cluster():
    """Two real worker processes, shared by the tests of this module (starting one takes ~1 s)."""
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
    ) as c:
        yield c


@pytest.fixture
def picklable_toy(toy_dtw):
    """The test backend lives in a conftest that workers cannot import: ship its module by value."""
    import cloudpickle

    module = sys.modules[type(toy_dtw).__module__]
    cloudpickle.register_pickle_by_value(module)
    yield toy_dtw
    cloudpickle.unregister_pickle_by_value(module)


@pytest.mark.parametrize("block_size", [4, 64])
def test_cluster_result_equals_single_machine(cluster, picklable_toy, series, block_size):
    reports = []
    got = DaskCompute(address=cluster.scheduler_address, block_size=block_size).pairwise(
        picklable_toy, series, progress=lambda done, total: reports.append((done, total))
    )
    expected = LocalCompute(block_size=block_size).pairwise(picklable_toy, series)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0)
    np.testing.assert_allclose(got, picklable_toy.pairwise(series), rtol=1e-12, atol=0)
    total = len(iter_blocks(len(series), block_size))
    assert reports == [(k, total) for k in range(1, total + 1)]
    assert picklable_toy.calls[-1][0] == "pairwise"  # the blocks ran on the workers, not here


def test_without_address_starts_its_own_local_cluster(picklable_toy, series):
    # threads keep this one fast; the processes path is covered by the shared cluster above
    compute = lfd.create("compute", "dask", address="", n_workers=1, processes=False, block_size=5)
    np.testing.assert_allclose(compute.pairwise(picklable_toy, series), picklable_toy.pairwise(series), rtol=1e-12)


def test_backend_error_on_a_worker_reaches_the_caller(cluster, picklable_toy, series):
    class Broken(type(picklable_toy)):
        def pairwise_block(self, rows, cols):
            raise FloatingPointError("backend exploded on a worker")

    with pytest.raises(FloatingPointError, match="backend exploded on a worker"):
        DaskCompute(address=cluster.scheduler_address, block_size=4).pairwise(Broken(), series)


def test_backend_class_unknown_to_the_workers_is_explained(cluster, toy_dtw, series, monkeypatch):
    ghost = types.ModuleType("lfd_ghost_backend")  # importable here only, never on the workers
    ghost_cls = type("GhostDTW", (type(toy_dtw),), {"__module__": "lfd_ghost_backend"})
    ghost.GhostDTW = ghost_cls
    monkeypatch.setitem(sys.modules, "lfd_ghost_backend", ghost)
    with pytest.raises(
        StageUnavailableError,
        match=r"cannot send the DTW backend GhostDTW \(module "
        r"'lfd_ghost_backend'\) to the workers: expected its class to "
        r"be importable there, received .*lfd_ghost_backend.*"
        r"Install the package that provides it",
    ):
        DaskCompute(address=cluster.scheduler_address).pairwise(ghost_cls(), series)


def test_unreachable_scheduler_is_explained(toy_dtw, series):
    with socket_free_port() as port:
        compute = DaskCompute(address=f"tcp://127.0.0.1:{port}", timeout=0.5)
        with pytest.raises(
            StageUnavailableError,
            match=rf"cannot reach the Dask scheduler at 'tcp://127\.0\.0\.1:"
            rf"{port}': expected a running scheduler within 0\.5 s, "
            r"received .*Start one \(`dask scheduler`",
        ):
            compute.pairwise(toy_dtw, series)


def test_missing_extra_names_it(toy_dtw, series, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # what `import distributed` sees without the extra
    with pytest.raises(
        StageUnavailableError,
        match=r"compute=dask needs Dask distributed: expected the "
        r"'distributed' package to be importable, received "
        r"(ModuleNotFound|Import)Error: .*`pip install lfd\[dask\]`",
    ):
        DaskCompute().pairwise(toy_dtw, series)


@pytest.mark.parametrize(
    "params, match",
    [
        ({"timeout": 0}, r"The 'timeout' parameter of DaskCompute must be a float in \(0, inf\)\. Got 0 instead\."),
        ({"address": 8786}, r"The 'address' parameter of DaskCompute must be a str or None\. Got 8786 instead\."),
        ({"processes": "yes"}, r"The 'processes' parameter of DaskCompute must be a bool\. Got 'yes' instead\."),
    ],
)
def test_bad_parameters_are_explained(params, match):
    with pytest.raises(ParameterError, match=match):
        lfd.create("compute", "dask", **params)


class socket_free_port:
    """A TCP port on localhost that nothing listens on (bound, then released)."""

    def __enter__(self) -> int:
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    def __exit__(self, *exc: object) -> None:
        return None


def test_a_registered_backend_runs_on_the_workers_as_installed(cluster, series_factory):
    """No pickling by value: the workers import the backend's plugin package themselves.

    One backend that needs no JIT compilation keeps this fast (numba would compile in every worker).
    """
    series = series_factory(9, seed=5, lengths=(20, 40))
    dtw = lfd.create("dtw", "dtaidistance")  # a built-in plugin, registered through its entry point
    got = DaskCompute(address=cluster.scheduler_address, block_size=4).pairwise(dtw, series)
    np.testing.assert_allclose(got, dtw.pairwise(series), rtol=1e-9, atol=1e-12, err_msg="dtw=dtaidistance")
