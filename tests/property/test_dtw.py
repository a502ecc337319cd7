"""DTW properties, for every installed backend and the reference :mod:`lfd.maths.dtw`.

- symmetric: ``D(a, b) == D(b, a)`` (per-dimension distances) and the path of ``(b, a)``
  costs what the path of ``(a, b)`` costs;
- zero on identical series (computed, not the diagonal of ``pairwise``, which is filled in);
- every backend agrees with the reference: distances to 1e-9 relative; paths are warping
  paths whose cost is the reference's optimal cost (ties may pick another path of that cost).

The third-party ``banded`` backend runs with ``window=None`` (no band: exact DTW).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given

import lfd
from lfd.errors import StageUnavailableError
from lfd.maths import dtw as ref
from tests.property import PROPERTY, pairs_of_series

COSTS = ("squared", "absolute")
BACKENDS = ("numba", "dtaidistance", "tslearn", "banded")
RTOL = 1e-9
# banded without a window is exact DTW; dtaidistance's OpenMP loop costs 30 ms a call on tiny inputs
# (tests/plugins/test_dtw_backends.py checks that it changes nothing)
EXTRA: dict[str, dict[str, Any]] = {"banded": {"window": None}, "dtaidistance": {"parallel": False}}


class Reference:
    """:mod:`lfd.maths.dtw` behind the DTW stage interface."""

    def __init__(self, cost: str) -> None:
        self.cost = cost

    def pairwise_block(self, rows: list[np.ndarray], cols: list[np.ndarray]) -> np.ndarray:
        return ref.pairwise_block(rows, cols, self.cost)

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return ref.path(a, b, self.cost)


def _installed() -> dict[tuple[str, str], Any]:
    """``(backend, cost) -> stage`` for every backend that is registered and whose library imports."""
    out: dict[tuple[str, str], Any] = {}
    names = set(lfd.available("dtw"))
    probe = [np.zeros((2, 1)), np.ones((3, 1))]
    for name in BACKENDS:
        if name not in names:
            continue
        for cost in COSTS:
            stage = lfd.create("dtw", name, cost=cost, **EXTRA.get(name, {}))
            try:
                stage.pairwise_block(probe[:1], probe[1:])
            except StageUnavailableError:
                break
            out[(name, cost)] = stage
    return out


INSTALLED = _installed()
ALL = [("reference", cost) for cost in COSTS] + sorted(INSTALLED)
IDS = [f"{name}-{cost}" for name, cost in ALL]


def _stage(name: str, cost: str) -> Any:
    return Reference(cost) if name == "reference" else INSTALLED[(name, cost)]


def _scale(*arrays: np.ndarray) -> float:
    """The size of the largest possible distance: tolerances are relative to it."""
    return 1.0 + sum(float(np.abs(x).sum()) for x in arrays) ** 2


def test_every_registered_backend_is_covered():
    missing = sorted(set(BACKENDS) & set(lfd.available("dtw")) - {name for name, _ in INSTALLED})
    if missing:
        pytest.skip(f"registered but not importable here: {missing}")
    assert {"numba", "dtaidistance", "tslearn"} <= {name for name, _ in INSTALLED}


@pytest.mark.parametrize(("name", "cost"), ALL, ids=IDS)
@PROPERTY
@given(pair=pairs_of_series())
def test_distances(name: str, cost: str, pair: tuple[np.ndarray, np.ndarray]):
    """Symmetric, zero on identical series, and (backends) equal to the reference."""
    a, b = pair
    dtw = _stage(name, cost)
    got = dtw.pairwise_block([a, b], [a.copy(), b.copy()])  # other list objects: every pair is computed
    assert got.shape == (2, 2, a.shape[1]) and np.isfinite(got).all() and (got >= 0).all()
    np.testing.assert_array_equal(got[[0, 1], [0, 1]], 0.0)
    np.testing.assert_allclose(got, got.transpose(1, 0, 2), rtol=1e-12, atol=1e-12 * _scale(a, b))
    if name != "reference":
        want = ref.pairwise_block([a, b], [a, b], cost)
        np.testing.assert_allclose(got, want, rtol=RTOL, atol=1e-12 * _scale(a, b))


@pytest.mark.parametrize(("name", "cost"), ALL, ids=IDS)
@PROPERTY
@given(pair=pairs_of_series())
def test_paths(name: str, cost: str, pair: tuple[np.ndarray, np.ndarray]):
    """Warping paths of the optimal cost, both ways; the identical series' path costs 0."""
    a, b = pair
    dtw = _stage(name, cost)
    optimal = ref.optimal_cost(a, b, cost)
    for x, y in ((a, b), (b, a)):
        p = dtw.path(x, y)
        assert p.dtype == np.int64 and ref.is_warping_path(p, len(x), len(y)), p.tolist()
        assert ref.path_cost(x, y, p, cost) == pytest.approx(optimal, rel=RTOL, abs=1e-12 * _scale(a, b))
    same = dtw.path(a, a.copy())
    assert ref.is_warping_path(same, len(a), len(a)) and ref.path_cost(a, a, same, cost) == 0.0
