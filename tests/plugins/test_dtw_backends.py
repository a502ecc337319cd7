"""Every DTW backend against the reference and against each other, both costs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import lfd
from lfd.errors import DataError, ParameterError
from lfd.maths import dtw as ref
from lfd.stages import DTW
from tests.conftest import REPO, shared_data

BACKENDS = ("numba", "dtaidistance", "tslearn")
COSTS = ("squared", "absolute")


def walks(rng: np.random.Generator, lengths, n_dims: int = 7) -> list[np.ndarray]:
    return [np.cumsum(rng.normal(size=(int(k), n_dims)), axis=0) for k in lengths]


@pytest.fixture(scope="module")
def small():
    """Unequal lengths 1..23 (every remainder of the 4-row strips), 7 dimensions."""
    rng = np.random.default_rng(7)
    return walks(rng, [1, 2, 3, 4, 5, 9, 14, 23])


@pytest.fixture(scope="module")
def expected(small):
    return {cost: ref.pairwise_block(small, small, cost) for cost in COSTS}


def test_registered_and_configured():
    assert set(BACKENDS) <= set(lfd.available("dtw"))
    for name in BACKENDS:
        conf = yaml.safe_load((REPO / "conf" / "dtw" / f"{name}.yaml").read_text())
        dtw = lfd.create("dtw", name)
        assert isinstance(dtw, DTW)
        assert conf.pop("name") == name
        assert conf == dtw.get_params() == type(dtw).default_params()


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("cost", COSTS)
def test_pairwise_matches_reference(name, cost, small, expected):
    D = lfd.create("dtw", name, cost=cost).pairwise(small)
    assert D.shape == (len(small), len(small), 7)
    np.testing.assert_allclose(D, expected[cost], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(D, D.transpose(1, 0, 2))
    np.testing.assert_array_equal(np.diagonal(D, axis1=0, axis2=1), 0.0)


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("cost", COSTS)
def test_block_matches_reference(name, cost, small, expected):
    rows, cols = small[5:], small[:6]  # overlapping, unequal sizes, not the same list object
    B = lfd.create("dtw", name, cost=cost).pairwise_block(rows, cols)
    assert B.shape == (3, 6, 7)
    np.testing.assert_allclose(B, expected[cost][5:, :6], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", BACKENDS)
def test_single_series_and_single_dimension(name):
    rng = np.random.default_rng(2)
    one = walks(rng, [6], 1)
    np.testing.assert_array_equal(lfd.create("dtw", name).pairwise(one), np.zeros((1, 1, 1)))
    two = walks(rng, [6, 11], 1)
    np.testing.assert_allclose(lfd.create("dtw", name).pairwise(two), ref.pairwise_block(two, two), rtol=1e-12)


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("cost", COSTS)
def test_path_is_an_optimal_warping_path(name, cost):
    rng = np.random.default_rng(11)
    dtw = lfd.create("dtw", name, cost=cost)
    for n, m, n_dims in [(1, 1, 7), (1, 5, 7), (6, 1, 3), (17, 12, 7), (30, 41, 9)]:
        a, b = walks(rng, [n, m], n_dims)
        p = dtw.path(a, b)
        assert p.dtype == np.int64 and p.ndim == 2 and p.shape[1] == 2
        assert ref.is_warping_path(p, n, m)
        assert ref.path_cost(a, b, p, cost) == pytest.approx(ref.optimal_cost(a, b, cost), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("cost", COSTS)
def test_backends_agree_on_real_demonstrations(cost):
    """RoboTasks9 'pouring' (real kinesthetic Franka demos), cut to unequal lengths."""
    demos = np.load(shared_data("robottasks9", "pouring.npy"), allow_pickle=False)
    series = [d[: 1000 - 90 * k] for k, d in enumerate(demos[:4])]
    results = {name: lfd.create("dtw", name, cost=cost).pairwise(series) for name in BACKENDS}
    assert results["numba"][0, 1].min() > 0  # real, different demonstrations
    for name in BACKENDS[1:]:
        np.testing.assert_allclose(results[name], results["numba"], rtol=1e-9, atol=1e-9)
    a, b = series[0][::4], series[3][::5]
    costs = {name: ref.path_cost(a, b, lfd.create("dtw", name, cost=cost).path(a, b), cost) for name in BACKENDS}
    assert costs["dtaidistance"] == pytest.approx(costs["numba"], rel=1e-9)
    assert costs["tslearn"] == pytest.approx(costs["numba"], rel=1e-9)


# ----------------------------------------------------------------- errors
@pytest.mark.parametrize("name", BACKENDS)
def test_invalid_series_are_rejected(name):
    dtw = lfd.create("dtw", name)
    good = np.zeros((4, 7))
    with pytest.raises(DataError, match=r"DTW rows\[1\] is not 2-D: expected shape \(n_samples, n_dims\)"):
        dtw.pairwise([good, np.zeros(4)])
    with pytest.raises(DataError, match=r"DTW rows\[1\] has 6 dimensions but rows\[0\] has 7"):
        dtw.pairwise([good, np.zeros((4, 6))])
    with pytest.raises(
        DataError, match=r"DTW rows\[0\] has a non-finite value \(NaN or inf\) at sample 2, dimension 3"
    ):
        bad = good.copy()
        bad[2, 3] = np.nan
        dtw.pairwise([bad, good])
    with pytest.raises(DataError, match=r"DTW rows\[1\] has no samples: expected at least 1 sample"):
        dtw.pairwise([good, np.zeros((0, 7))])
    with pytest.raises(DataError, match=r"DTW cols\[0\] has no samples"):
        dtw.pairwise_block([good], [np.zeros((0, 7))])
    with pytest.raises(DataError, match=r"DTW rows have 7 dimensions but cols have 3: expected the same number"):
        dtw.pairwise_block([good], [np.zeros((4, 3))])
    with pytest.raises(DataError, match=r"DTW received no rows: expected at least one"):
        dtw.pairwise([])
    with pytest.raises(DataError, match=r"DTW a have 7 dimensions but b have 2"):
        dtw.path(good, np.zeros((4, 2)))
    with pytest.raises(DataError, match=r"DTW b\[0\] has a non-finite value"):
        dtw.path(good, np.full((3, 7), np.inf))
    with pytest.raises(DataError, match=r"DTW a\[0\] is not 2-D"):
        dtw.path(np.zeros(3), good)


@pytest.mark.parametrize("name", BACKENDS)
def test_invalid_cost_parameter(name):
    with pytest.raises(
        ParameterError,
        match=r"The 'cost' parameter of \w+DTW must be one of 'squared', 'absolute'\. "
        r"Got 'cubic' instead\.",
    ):
        lfd.create("dtw", name, cost="cubic")
    dtw = lfd.create("dtw", name)
    dtw.cost = "l1"  # set after construction: checked again when used
    with pytest.raises(ParameterError, match="Got 'l1' instead"):
        dtw.pairwise([np.zeros((2, 1))])
    with pytest.raises(ParameterError, match="Got 'l1' instead"):
        dtw.path(np.zeros((2, 1)), np.zeros((2, 1)))


def test_dtaidistance_parallel_parameter():
    with pytest.raises(
        ParameterError,
        match=r"The 'parallel' parameter of DtaidistanceDTW must be a bool\. "
        r"Got 'yes' instead\.",
    ):
        lfd.create("dtw", "dtaidistance", parallel="yes")
    rng = np.random.default_rng(5)
    series = walks(rng, [30, 40, 25])
    serial = lfd.create("dtw", "dtaidistance", parallel=False).pairwise(series)
    np.testing.assert_array_equal(serial, lfd.create("dtw", "dtaidistance", parallel=True).pairwise(series))


@pytest.mark.parametrize("cost", COSTS)
def test_dtaidistance_pruning_keeps_the_distances_exact(cost):
    """use_pruning skips cells above the Euclidean bound; real and random series, unequal lengths, blocks."""
    demos = np.load(shared_data("robottasks9", "pouring.npy"), allow_pickle=False)
    real = [d[: 600 - 70 * k] for k, d in enumerate(demos[:4])]
    rng = np.random.default_rng(8)
    for series in (real, walks(rng, [30, 45, 25, 60])):
        pruned = lfd.create("dtw", "dtaidistance", cost=cost, use_pruning=True)
        plain = lfd.create("dtw", "dtaidistance", cost=cost, use_pruning=False)
        np.testing.assert_array_equal(pruned.pairwise(series), plain.pairwise(series))
        np.testing.assert_array_equal(
            pruned.pairwise_block(series[:2], series[2:]), plain.pairwise_block(series[:2], series[2:])
        )
    with pytest.raises(ParameterError, match=r"The 'use_pruning' parameter of DtaidistanceDTW must be a bool"):
        lfd.create("dtw", "dtaidistance", use_pruning=1.5)


@pytest.mark.parametrize("name", BACKENDS)
def test_the_cost_constraint_is_the_contracts(name):
    cls = type(lfd.create("dtw", name))
    # one declaration (lfd.stages.DTW, over lfd.maths.dtw.COSTS) that every backend inherits
    assert cls._parameter_constraints["cost"] is DTW._parameter_constraints["cost"]
    assert DTW._parameter_constraints["cost"][0].values == ref.COSTS


def test_a_dtw_without_a_cost_option_is_not_checked_for_one():
    class Plain(DTW):  # a third-party backend with another local cost and no cost option
        def pairwise_block(self, rows, cols):
            return np.zeros((len(rows), len(cols), 1))

        def path(self, a, b):
            return np.zeros((1, 2), dtype=int)

    Plain().validate_params()
    assert Plain().get_params() == {}
