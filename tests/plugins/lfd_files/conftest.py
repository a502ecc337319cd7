"""Helpers for the source tests: small CSV recordings written into tmp_path."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest


def _pose_rows(n: int, seed: int = 0) -> np.ndarray:
    """A smooth (n, 8) block ``t, x, y, z, qx, qy, qz, qw`` with unit quaternions."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    pos = np.stack([0.4 + 0.1 * np.sin(t), 0.1 * np.cos(t), 0.3 - 0.05 * t], axis=1) + rng.normal(0, 1e-4, (n, 3))
    half = 0.3 * np.sin(t)  # rotation about z
    quat = np.stack([np.zeros(n), np.zeros(n), np.sin(half), np.cos(half)], axis=1)
    return np.hstack([t[:, None], pos, quat])


@pytest.fixture
def pose_rows() -> Callable[..., np.ndarray]:
    """``pose_rows(n, seed=0)``: a smooth (n, 8) block t, x, y, z, qx, qy, qz, qw."""
    return _pose_rows


@pytest.fixture
def write_csv(tmp_path: Path) -> Callable[..., Path]:
    """``write_csv(name, header, rows)``: a CSV file in tmp_path; rows are sequences of cells."""

    def write(name: str, header: Sequence[str] | None, rows: Sequence[Sequence[object]]) -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = [",".join(header)] if header is not None else []
        lines += [",".join(str(c) for c in row) for row in rows]
        path.write_text("\n".join(lines) + "\n")
        return path

    return write
