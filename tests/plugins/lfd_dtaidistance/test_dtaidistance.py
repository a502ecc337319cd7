"""dtw=dtaidistance is optional: a missing package or C library gives a clear error."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import lfd
from lfd.errors import StageUnavailableError

SERIES = [np.zeros((3, 2)), np.ones((4, 2))]


def test_missing_package(monkeypatch):
    match = (
        r"dtw=dtaidistance needs the dtaidistance package: .* \(pip install 'lfd\[dtaidistance\]'\) or choose dtw=numba"
    )
    dtw = lfd.create("dtw", "dtaidistance")  # registration and construction need no import
    for loaded in [m for m in sys.modules if m == "dtaidistance" or m.startswith("dtaidistance.")]:
        monkeypatch.delitem(sys.modules, loaded)
    monkeypatch.setitem(sys.modules, "dtaidistance", None)  # "import dtaidistance" now raises ImportError
    with pytest.raises(StageUnavailableError, match=match):
        dtw.pairwise(SERIES)
    with pytest.raises(StageUnavailableError, match=match):
        dtw.path(SERIES[0], SERIES[1])


def test_dtaidistance_without_its_c_library(monkeypatch):
    from dtaidistance import dtw as dtai

    monkeypatch.setattr(dtai, "try_import_c", lambda verbose=False: False)
    with pytest.raises(
        StageUnavailableError,
        match=r"needs dtaidistance's compiled C library: expected "
        r"dtaidistance.dtw_cc, .* \(pip install --force-reinstall",
    ):
        lfd.create("dtw", "dtaidistance").pairwise(SERIES)


@pytest.mark.parametrize("cost", ["squared", "absolute"])
@pytest.mark.parametrize(("n", "m"), [(1, 1), (5, 3), (9, 7)])
def test_path_of_one_dimensional_series_is_optimal(cost, n, m):
    pytest.importorskip("dtaidistance")
    from lfd.maths import dtw as ref

    rng = np.random.default_rng(n * 10 + m)
    a, b = rng.normal(size=(n, 1)), rng.normal(size=(m, 1))
    path = lfd.create("dtw", "dtaidistance", cost=cost).path(a, b)  # dtaidistance's C path refuses (n, 1) buffers

    def total(p):
        diff = a[p[:, 0], 0] - b[p[:, 1], 0]
        return float(np.sum(diff**2 if cost == "squared" else np.abs(diff)))

    assert path[0].tolist() == [0, 0] and path[-1].tolist() == [n - 1, m - 1]
    assert total(path) == pytest.approx(total(ref.path(a, b, cost)))
