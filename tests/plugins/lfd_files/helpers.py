"""What the files-source tests share: loading through the registry, and smooth test poses."""

from __future__ import annotations

import numpy as np

import lfd


def load(path, **params):
    return lfd.create("source", "files", path=str(path), **params).load()


def poses(n: int, seed: int = 0, scale: float = 1.0, wxyz: bool = False) -> np.ndarray:
    """(n, 7) smooth poses about (0.45, 0.1, 0.25) m, times ``scale``; quaternion x-first unless ``wxyz``."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    pos = np.stack([0.4 + 0.1 * s, 0.2 * s, 0.3 - 0.1 * s], axis=1) + rng.normal(0, 1e-3, (n, 3))
    q = np.stack([np.sin(0.4 * s), np.zeros(n), np.zeros(n), np.cos(0.4 * s)], axis=1)
    return np.hstack([pos * scale, q[:, [3, 0, 1, 2]] if wxyz else q])
