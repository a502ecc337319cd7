"""dtaidistance and tslearn are optional: a missing package or C library gives a clear error."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import lfd
from lfd.errors import StageUnavailableError

SERIES = [np.zeros((3, 2)), np.ones((4, 2))]


@pytest.mark.parametrize(("name", "module", "match"), [
    ("dtaidistance", "dtaidistance", r"dtw=dtaidistance needs the dtaidistance package: .* "
                                     r"\(pip install 'lfd\[dtaidistance\]'\) or choose dtw=numba"),
    ("tslearn", "tslearn", r"dtw=tslearn needs the tslearn package: .* \(pip install 'lfd\[tslearn\]'\) "
                           r"or choose dtw=numba"),
])
def test_missing_package(monkeypatch, name, module, match):
    dtw = lfd.create("dtw", name)  # registration and construction need no import
    for loaded in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
        monkeypatch.delitem(sys.modules, loaded)
    monkeypatch.setitem(sys.modules, module, None)  # "import module" now raises ImportError
    with pytest.raises(StageUnavailableError, match=match):
        dtw.pairwise(SERIES)
    with pytest.raises(StageUnavailableError, match=match):
        dtw.path(SERIES[0], SERIES[1])


def test_dtaidistance_without_its_c_library(monkeypatch):
    from dtaidistance import dtw as dtai

    monkeypatch.setattr(dtai, "try_import_c", lambda verbose=False: False)
    with pytest.raises(StageUnavailableError, match=r"needs dtaidistance's compiled C library: expected "
                                                    r"dtaidistance.dtw_cc, .* \(pip install --force-reinstall"):
        lfd.create("dtw", "dtaidistance").pairwise(SERIES)
