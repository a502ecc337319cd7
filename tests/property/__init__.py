"""Property-based tests (hypothesis) over the stages' inputs: shared settings and strategies.

Every test uses :data:`PROPERTY` (or a copy with its own ``max_examples``): no deadline
(the first numba call in a process loads its cache), derandomised (the same examples on
every run and every machine) and no example database (nothing written to the work tree).
The whole folder runs in a few seconds on 2 cores.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

__all__ = ["PROPERTY", "series", "pairs_of_series", "spd", "unit_quaternion"]

PROPERTY = settings(
    deadline=None,
    derandomize=True,
    database=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# bounded values: squared costs of 1e3 stay far from overflow; small integers make ties (equal-cost paths)
_VALUES = st.one_of(
    st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, width=64),
    st.integers(-3, 3).map(float),
)


def series(n_dims: int, max_len: int = 10) -> st.SearchStrategy[np.ndarray]:
    """One DTW series, shape (n, n_dims) with 1 <= n <= max_len."""
    return hnp.arrays(np.float64, st.tuples(st.integers(1, max_len), st.just(n_dims)), elements=_VALUES)


@st.composite
def pairs_of_series(draw: Any, max_dims: int = 4, max_len: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Two series with the same number of dimensions and independent lengths."""
    n_dims = draw(st.integers(1, max_dims))
    return draw(series(n_dims, max_len)), draw(series(n_dims, max_len))


def spd(rng: np.random.Generator, d: int, scale: float = 1.0, floor: float = 0.05) -> np.ndarray:
    """A random symmetric positive definite (d, d) matrix, eigenvalues at least ``floor * scale**2``."""
    a = rng.uniform(-1.0, 1.0, (d, d)) * scale
    return a @ a.T + floor * scale**2 * np.eye(d)


def unit_quaternion(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Uniformly random unit quaternions, shape (4,) or (n, 4)."""
    q = rng.normal(size=(1 if n is None else n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q[0] if n is None else q
