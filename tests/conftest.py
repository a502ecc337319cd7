"""Shared fixtures: where the real recorded data lives, isolated lfd paths, and the synthetic data sets.

The session compiles numba's kernels into a private cache (:func:`pytest_configure`),
never into the package's ``__pycache__`` or the user's numba cache.

The synthetic data are plain seeded builders in helper modules (``tests/online/synthetic_task.py``:
the assembly task; ``tests/maths/mixtures.py``: Gaussian mixtures and pose demonstrations),
exposed here as fixtures because tests of several layers use them.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import types
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


def pytest_configure(config: pytest.Config) -> None:
    """Point numba's disk cache at a folder of this session, before any test imports numba.

    Subprocesses that the tests start inherit it. A test run must not leave compiled
    kernels in the package's ``__pycache__`` (issue 19: a wrong entry written there by
    the test suite was loaded by every later process), nor load a stale one from there.
    """
    cache = tempfile.mkdtemp(prefix="lfd-test-numba-cache-")
    os.environ["NUMBA_CACHE_DIR"] = cache
    config.add_cleanup(lambda: shutil.rmtree(cache, ignore_errors=True))


def shared_data(*parts: str) -> Path:
    """Path into ../shared/data; skips the test with a clear reason when it is absent."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"real demonstration data not found at {path} (../shared/data is absent on this machine)")
    return path


@pytest.fixture
def lfd_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A private recordings store and task library for one test (LFD_HOME)."""
    home = tmp_path / "lfd-home"
    monkeypatch.setenv("LFD_HOME", str(home))
    return home


def home_with_tasks(folder: Path, *tasks) -> Path:
    """``folder/home`` holding a task library with ``tasks``, stored in that order: an ``LFD_HOME`` for CLI runs."""
    from lfd.io.library import TaskLibrary

    home = folder / "home"
    home.mkdir()
    with TaskLibrary(home / "library.sqlite") as lib:
        for task in tasks:
            lib.add(task)
    return home


@pytest.fixture
def assembly_home(tmp_path: Path, assembly) -> Path:
    """An lfd home whose library holds the synthetic assembly task as version 1."""
    return home_with_tasks(tmp_path, assembly)


@pytest.fixture(scope="session")
def synth() -> types.ModuleType:
    """The module that builds synthetic recordings, arm results, tasks and scenes (tests/online/synthetic_task.py)."""
    from tests.online import synthetic_task

    return synthetic_task


@pytest.fixture(scope="session")
def assembly(synth):
    """The segmented synthetic assembly task (left: A on C, right: B next to C)."""
    return synth.task(seed=0)


@pytest.fixture
def data() -> types.SimpleNamespace:
    """``data.clean_mixture(seed)``, ``.two_demos(seed)``, ``.real_pose_demos(path)`` (tests/maths/mixtures.py)."""
    from tests.maths.mixtures import clean_mixture, real_pose_demos, two_demos

    return types.SimpleNamespace(clean_mixture=clean_mixture, two_demos=two_demos, real_pose_demos=real_pose_demos)
