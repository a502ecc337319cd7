"""compute=local: blockwise, memory-bounded, same result as dtw.pairwise."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from omegaconf import OmegaConf

import lfd
from lfd.errors import ParameterError
from lfd_compute.blocks import iter_blocks
from lfd_compute.local import LocalCompute
from tests.conftest import REPO

CONF = REPO / "conf" / "compute"


@pytest.mark.parametrize("block_size", [1, 4, 5, 13, 64])
@pytest.mark.parametrize("n_jobs", [1, 2])
def test_equals_dtw_pairwise(toy_dtw, series, block_size, n_jobs):
    expected = toy_dtw.pairwise(series)
    reports = []
    got = LocalCompute(block_size=block_size, n_jobs=n_jobs).pairwise(
        toy_dtw, series, progress=lambda done, total: reports.append((done, total))
    )
    assert got.shape == (13, 13, 7) and got.dtype == np.float64
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(got, got.transpose(1, 0, 2))
    assert not got[np.arange(13), np.arange(13)].any()
    total = len(iter_blocks(13, block_size))
    assert reports == [(k, total) for k in range(1, total + 1)]


def test_asks_the_backend_for_the_upper_triangle_only(toy_dtw, series):
    LocalCompute(block_size=5).pairwise(toy_dtw, series)
    # 13 series in blocks of 5, 5, 3: diagonal blocks through pairwise() (a backend may use symmetry)
    assert toy_dtw.calls == [
        ("pairwise", 5, 5),
        ("block", 5, 5),
        ("block", 5, 3),
        ("pairwise", 5, 5),
        ("block", 5, 3),
        ("pairwise", 3, 3),
    ]


def test_holds_no_more_than_the_output_and_a_block(toy_dtw, series_factory):
    series = series_factory(60, seed=3, lengths=(3, 5))
    compute = LocalCompute(block_size=8)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        out = compute.pairwise(toy_dtw, series)
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    # the output is 60 * 60 * 7 * 8 = 201,600 bytes; one 8 x 8 block of the toy backend is far below 64 kB
    assert out.nbytes <= peak < out.nbytes + 64_000


def test_backend_error_reaches_the_caller_from_the_thread_pool(toy_dtw, series):
    class Broken(type(toy_dtw)):
        def pairwise_block(self, rows, cols):
            raise FloatingPointError("backend exploded")

    with pytest.raises(FloatingPointError, match="backend exploded"):
        LocalCompute(block_size=4, n_jobs=2).pairwise(Broken(), series)


@pytest.mark.parametrize(
    "params, match",
    [
        (
            {"block_size": 0},
            r"The 'block_size' parameter of LocalCompute must be an int in \[1, inf\)\. Got 0 instead\.",
        ),
        ({"n_jobs": 1.5}, r"The 'n_jobs' parameter of LocalCompute must be an int in \[1, inf\)\. Got 1\.5 instead\."),
    ],
)
def test_bad_parameters_are_explained(toy_dtw, series, params, match):
    with pytest.raises(ParameterError, match=match):
        lfd.create("compute", "local", **params)
    with pytest.raises(ParameterError, match=match):  # built directly, checked when used
        LocalCompute(**params).pairwise(toy_dtw, series)


@pytest.mark.parametrize("yaml", sorted(CONF.glob("*.yaml")), ids=lambda p: p.stem)
def test_config_files_hold_every_constructor_default(yaml):
    cfg = OmegaConf.to_container(OmegaConf.load(yaml))
    name = cfg.pop("name")
    assert name == yaml.stem and name in lfd.available("compute")
    stage = lfd.create("compute", name, **cfg)
    assert cfg == type(stage).default_params()


def test_registered_as_the_compute_slot():
    assert {"local", "dask"} <= set(lfd.available("compute"))
    assert isinstance(lfd.create("compute", "local"), LocalCompute)


def test_real_backends_give_their_own_pairwise(series_factory):
    names = lfd.available("dtw")
    assert {"numba", "dtaidistance", "tslearn"} <= set(names)  # the built-in backends, and any installed one
    series = series_factory(11, seed=11, lengths=(20, 40))
    for name in names:
        dtw = lfd.create("dtw", name)
        np.testing.assert_allclose(
            LocalCompute(block_size=4).pairwise(dtw, series),
            dtw.pairwise(series),
            rtol=1e-9,
            atol=1e-12,
            err_msg=f"dtw={name}",
        )
