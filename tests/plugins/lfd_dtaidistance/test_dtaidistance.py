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
