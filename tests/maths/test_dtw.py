"""The reference DTW (lfd/maths/dtw.py) against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lfd.errors import DataError
from lfd.maths import dtw as ref


def all_warping_paths(n: int, m: int):
    """Every path from (0, 0) to (n-1, m-1) with steps (1, 0), (0, 1), (1, 1)."""

    def extend(path):
        i, j = path[-1]
        if (i, j) == (n - 1, m - 1):
            yield np.array(path)
            return
        for di, dj in ((1, 0), (0, 1), (1, 1)):
            if i + di < n and j + dj < m:
                yield from extend(path + [(i + di, j + dj)])

    yield from extend([(0, 0)])


def delannoy(n: int, m: int) -> int:
    """How many warping paths an (n, m) grid has (the Delannoy number D(n-1, m-1))."""
    a, b = n - 1, m - 1
    return sum(
        2**k
        * int(np.prod(range(a - k + 1, a + 1), dtype=np.int64) // np.prod(range(1, k + 1), dtype=np.int64))
        * int(np.prod(range(b - k + 1, b + 1), dtype=np.int64) // np.prod(range(1, k + 1), dtype=np.int64))
        for k in range(min(a, b) + 1)
    )


@pytest.mark.parametrize(("n", "m"), [(1, 1), (1, 4), (3, 2), (4, 4), (5, 3)])
def test_enumeration_is_complete(n, m):
    paths = list(all_warping_paths(n, m))
    assert len(paths) == delannoy(n, m)
    assert len({p.tobytes() for p in paths}) == len(paths)
    assert all(ref.is_warping_path(p, n, m) for p in paths)


@pytest.mark.parametrize("cost", ["squared", "absolute"])
@pytest.mark.parametrize("seed", range(6))
def test_reference_is_the_minimum_over_all_paths(cost, seed):
    rng = np.random.default_rng(seed)
    n, m, n_dims = (int(v) for v in rng.integers(1, 6, 3))
    a, b = rng.normal(size=(n, n_dims)), rng.normal(size=(m, n_dims))
    costs = [ref.path_cost(a, b, p, cost) for p in all_warping_paths(n, m)]
    assert ref.optimal_cost(a, b, cost) == pytest.approx(min(costs), rel=1e-12)
    best = ref.path(a, b, cost)
    assert ref.is_warping_path(best, n, m)
    assert ref.path_cost(a, b, best, cost) == pytest.approx(min(costs), rel=1e-12)
    per_dim = [
        min(ref.path_cost(a[:, d : d + 1], b[:, d : d + 1], p, cost) for p in all_warping_paths(n, m))
        for d in range(n_dims)
    ]
    expected = np.sqrt(per_dim) if cost == "squared" else np.array(per_dim)
    np.testing.assert_allclose(ref.distances(a, b, cost), expected, rtol=1e-12)


def test_pairwise_block_matches_distances_and_is_symmetric():
    rng = np.random.default_rng(3)
    series = [rng.normal(size=(k, 3)) for k in (4, 7, 2)]
    D = ref.pairwise_block(series, series)
    assert D.shape == (3, 3, 3)
    np.testing.assert_array_equal(D, D.transpose(1, 0, 2))
    np.testing.assert_array_equal(np.diagonal(D, axis1=0, axis2=1), 0.0)
    np.testing.assert_array_equal(D[0, 2], ref.distances(series[0], series[2]))


def test_known_value_by_hand():
    a = np.array([[0.0], [1.0], [2.0]])
    b = np.array([[0.0], [2.0]])
    # best path (0,0) (1,0)|(1,1) (2,1): costs 0 + 1 + 0 either way
    assert ref.optimal_cost(a, b, "absolute") == 1.0
    assert ref.optimal_cost(a, b, "squared") == 1.0
    np.testing.assert_array_equal(ref.path(a, b), [[0, 0], [1, 0], [2, 1]])  # ties: diagonal, then up


def test_is_warping_path_rejects_bad_paths():
    good = np.array([[0, 0], [1, 1], [1, 2]])
    assert ref.is_warping_path(good, 2, 3)
    assert not ref.is_warping_path(good[1:], 2, 3)  # does not start at (0, 0)
    assert not ref.is_warping_path(good[:-1], 2, 3)  # does not end at (n-1, m-1)
    assert not ref.is_warping_path(np.array([[0, 0], [1, 2]]), 2, 3)  # jumps a column
    assert not ref.is_warping_path(np.array([[0, 0], [1, 1], [0, 2], [1, 2]]), 2, 3)  # goes back
    assert not ref.is_warping_path(np.zeros((0, 2), int), 2, 3)


def test_unknown_cost():
    with pytest.raises(DataError, match=r"Unknown DTW cost 'cubic': expected one of \['squared', 'absolute'\]"):
        ref.local_cost(np.zeros((1, 1)), np.zeros((1, 1)), "cubic")
    with pytest.raises(DataError, match="Unknown DTW cost 'l2'"):
        ref.path_cost(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 2), int), "l2")


def test_enumeration_agrees_with_a_brute_force_filter():
    # independently: every increasing sequence of cells, kept when it obeys the step rule
    n, m = 3, 3
    found = {p.tobytes() for p in all_warping_paths(n, m)}
    brute = set()
    cells = [(i, j) for i in range(n) for j in range(m)]
    for length in range(max(n, m), n + m):
        for combo in itertools.combinations(cells, length):
            p = np.array(combo)
            if ref.is_warping_path(p, n, m):
                brute.add(p.tobytes())
    assert found == brute
