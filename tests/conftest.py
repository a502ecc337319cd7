"""Shared fixtures: where the real recorded data lives, and isolated lfd paths."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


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
