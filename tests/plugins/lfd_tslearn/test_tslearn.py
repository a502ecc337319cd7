"""dtw=tslearn is optional: a missing package gives a clear error."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import lfd
from lfd.errors import StageUnavailableError

SERIES = [np.zeros((3, 2)), np.ones((4, 2))]


def test_missing_package(monkeypatch):
    match = r"dtw=tslearn needs the tslearn package: .* \(pip install 'lfd\[tslearn\]'\) or choose dtw=numba"
    dtw = lfd.create("dtw", "tslearn")  # registration and construction need no import
    for loaded in [m for m in sys.modules if m == "tslearn" or m.startswith("tslearn.")]:
        monkeypatch.delitem(sys.modules, loaded)
    monkeypatch.setitem(sys.modules, "tslearn", None)  # "import tslearn" now raises ImportError
    with pytest.raises(StageUnavailableError, match=match):
        dtw.pairwise(SERIES)
    with pytest.raises(StageUnavailableError, match=match):
        dtw.path(SERIES[0], SERIES[1])
