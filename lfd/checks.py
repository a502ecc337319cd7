"""The input checks every stage and the pipeline share, with errors that name the input and the sample.

- Recordings (:func:`check_recordings`, :func:`check_stream`, :func:`streams_for_arm`,
  :func:`require_recordings`): what every source calls on what it loaded and what the
  pipeline calls before learning. Absurd magnitudes (:data:`MAX_ABS_POSITION_M`,
  :data:`MAX_DURATION_S`) are refused here, at the border, before any maths overflows on them.
- DTW inputs (:func:`check_series`, :func:`check_pair`, :func:`check_block`, :func:`check_cost`):
  what every DTW backend calls before it computes; :func:`check_distances` for what it returns.
- Repairs: nothing is repaired silently. Code that repairs data (quaternion signs, norms, dropped
  samples) calls :func:`repaired`: logged on ``lfd.repairs``, counted by :func:`counting_repairs`.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar

import numpy as np

from lfd.errors import DataError, PluginError
from lfd.maths.dtw import COSTS, check_cost
from lfd.types import ArmStream, Recording

__all__ = [
    "MIN_SAMPLES",
    "QUATERNION_NORM_TOLERANCE",
    "MAX_ABS_POSITION_M",
    "MAX_DURATION_S",
    "check_stream",
    "check_recordings",
    "require_recordings",
    "streams_for_arm",
    "check_real",
    "check_distances",
    "repaired",
    "counting_repairs",
    "COSTS",
    "check_cost",
    "check_series",
    "check_pair",
    "check_same_dims",
    "check_block",
]

MIN_SAMPLES = 5
QUATERNION_NORM_TOLERANCE = 0.05
MAX_ABS_POSITION_M = 1e4  # metres: 10 km is no robot's workspace, far below where squares overflow float64
MAX_DURATION_S = 1e6  # seconds: 11.6 days for one demonstration (time stamps since 1970 are fine)

_log = logging.getLogger("lfd.repairs")
_repairs: ContextVar[Counter[str] | None] = ContextVar("lfd_repairs", default=None)


def check_stream(stream: ArmStream, where: str) -> None:
    """Raise :class:`DataError` when an arm stream cannot be learned from; ``where`` opens the message.

    ``where`` is e.g. ``"Recording 'x.csv', arm 'left',"``. Checked: length, finite values,
    magnitudes, strictly increasing time, unit quaternions.
    """
    n = len(stream)
    if n < MIN_SAMPLES:
        raise DataError(
            f"{where} is too short: expected at least {MIN_SAMPLES} samples, received {n}. "
            "Remove it or record a longer demonstration."
        )
    for field_name, values in (("t", stream.t), ("pose", stream.pose)):
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise DataError(
                f"{where} has a non-finite value (NaN or inf) in {field_name!r} at sample {row}: "
                f"expected finite numbers, received {values[row].tolist()}. "
                "Drop or interpolate the broken samples before loading."
            )
    _check_magnitudes(stream, where)
    steps = np.diff(stream.t)
    if (steps <= 0).any():
        row = int(np.argmax(steps <= 0)) + 1
        raise DataError(
            f"{where} has non-monotonic time at sample {row}: expected strictly increasing t, "
            f"received t[{row - 1}]={stream.t[row - 1]:.6g} then t[{row}]={stream.t[row]:.6g}. "
            "Sort the samples by time and remove duplicates."
        )
    norms = np.linalg.norm(stream.pose[:, 3:], axis=1)
    off = np.abs(norms - 1.0) > QUATERNION_NORM_TOLERANCE
    if off.any():
        row = int(np.argmax(off))
        raise DataError(
            f"{where} has a broken quaternion at sample {row}: expected a unit quaternion "
            f"(norm within {QUATERNION_NORM_TOLERANCE} of 1), received norm {norms[row]:.4g} "
            f"({stream.pose[row, 3:].tolist()}). Check the quaternion columns and their order "
            "(lfd expects qx, qy, qz, qw; set the source's quaternion option for w-first data)."
        )


def _check_magnitudes(stream: ArmStream, where: str) -> None:
    """Refuse values no demonstration has: the maths downstream would overflow or lose all precision."""
    position = np.abs(stream.pose[:, :3])
    if position.max() > MAX_ABS_POSITION_M:
        row, col = (int(v) for v in np.unravel_index(int(np.argmax(position)), position.shape))
        raise DataError(
            f"{where} has an absurd position at sample {row}: expected |{'xyz'[col]}| <= {MAX_ABS_POSITION_M:g} m "
            f"(positions in metres), received {stream.pose[row, col]:.6g}. Check the position columns and their "
            "units (the source's units option, e.g. source.units=mm)."
        )
    duration = float(stream.t[-1] - stream.t[0])
    if duration > MAX_DURATION_S:
        raise DataError(
            f"{where} lasts {duration:.6g} s: expected one demonstration of at most {MAX_DURATION_S:g} s, received "
            f"t from {stream.t[0]:.6g} to {stream.t[-1]:.6g}. Check that the time column is in seconds (not milli- "
            "or nanoseconds), or drop it and give the source's rate_hz."
        )


def check_recordings(recordings: Sequence[Recording]) -> None:
    """Check every arm stream of every recording (see :func:`check_stream`)."""
    for rec in recordings:
        for arm, stream in rec.arms.items():
            check_stream(stream, f"Recording {rec.name!r}, arm {arm!r},")


def require_recordings(recordings: Sequence[Recording], what: str) -> None:
    """Raise :class:`DataError` when there is nothing to learn from; ``what`` says where they came from."""
    if len(recordings) == 0:
        raise DataError(
            f"No recordings to learn from: {what} gave 0 recordings, expected at least two demonstrations. "
            "Point source.path at a file or folder that holds some (an empty .npz or a (0, n, 7) array holds "
            "none), or record them with python -m lfd stage=acquire."
        )


def check_real(values: np.ndarray, where: str) -> None:
    """Raise :class:`DataError` for a non-real (complex, object...) array: a float conversion would truncate it."""
    dtype = np.asarray(values).dtype
    if dtype.kind not in "biuf":
        raise DataError(
            f"{where} holds {dtype} values: expected real numbers (float or int), received dtype {dtype}. Converting "
            "would drop the imaginary part; pass the real values (np.real(x) if the imaginary part is zero)."
        )


def streams_for_arm(recordings: Sequence[Recording], arm: str, minimum: int = 2) -> list[ArmStream]:
    """The arm's stream from every recording that has it; at least ``minimum`` of them."""
    streams = [r.arms[arm] for r in recordings if arm in r.arms]
    if len(streams) < minimum:
        names = [r.name for r in recordings if arm in r.arms]
        raise DataError(
            f"Too few demonstrations for arm {arm!r}: expected at least {minimum}, received "
            f"{len(streams)} ({names}). Record more demonstrations (python -m lfd stage=acquire) "
            "or point source.path at a folder with more recordings."
        )
    return streams


# --------------------------------------------------------------------------- DTW inputs
def check_series(series: Sequence[np.ndarray], name: str = "series") -> list[np.ndarray]:
    """Check DTW inputs and return them as C-contiguous float64 arrays.

    Parameters
    ----------
    series : list of array-like, shape (n_i, D)
        Same ``D`` for all, ``n_i >= 1``, finite values.
    name : str
        How the series are called in error messages (``"rows"``, ``"a"``...).

    Returns
    -------
    list of ndarray, shape (n_i, D), float64

    Raises :class:`DataError` when not 2-D, empty, of different ``D``, complex, NaN or inf.
    """
    if len(series) == 0:
        raise DataError(
            f"DTW received no {name}: expected at least one (n, D) array, received an empty "
            "list. Pass at least one series."
        )
    out: list[np.ndarray] = []
    for k, s in enumerate(series):
        where = f"DTW {name}[{k}]"
        if isinstance(s, np.ndarray) and s.dtype.kind == "c":
            check_real(s, where)
        try:
            x = np.ascontiguousarray(s, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise DataError(
                f"{where} is not numeric: expected a 2-D float array (n_samples, n_dims), "
                f"received {type(s).__name__} ({exc}). Convert it with np.asarray(x, float)."
            ) from exc
        if x.ndim != 2:
            raise DataError(
                f"{where} is not 2-D: expected shape (n_samples, n_dims), received shape {x.shape}. "
                "Reshape it, e.g. x.reshape(-1, 1) for a single dimension."
            )
        if x.shape[0] < 1:
            raise DataError(
                f"{where} has no samples: expected at least 1 sample, received shape {x.shape}. "
                "Remove empty series before computing DTW."
            )
        if x.shape[1] != (out[0].shape[1] if out else x.shape[1]):
            raise DataError(
                f"{where} has {x.shape[1]} dimensions but {name}[0] has {out[0].shape[1]}: expected "
                f"the same number of columns in every series, received shape {x.shape}. "
                "Pass the same pose columns for every demonstration."
            )
        bad = ~np.isfinite(x)
        if bad.any():
            row, col = (int(v) for v in np.argwhere(bad)[0])
            raise DataError(
                f"{where} has a non-finite value (NaN or inf) at sample {row}, dimension {col}: "
                f"expected finite numbers, received {x[row, col]}. "
                "Drop or interpolate the broken samples first."
            )
        out.append(x)
    return out


def check_pair(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`check_series` for the two inputs of ``path(a, b)``, which must share ``D``."""
    (a,) = check_series([a], "a")
    (b,) = check_series([b], "b")
    check_same_dims(a.shape[1], b.shape[1], "a", "b")
    return a, b


def check_same_dims(d_first: int, d_second: int, first: str, second: str) -> None:
    """Raise :class:`DataError` when two groups of series have different ``D``."""
    if d_first != d_second:
        raise DataError(
            f"DTW {first} have {d_first} dimensions but {second} have {d_second}: expected the "
            f"same number of columns on both sides, received {d_first} and {d_second}. "
            "Pass the same pose columns on both sides."
        )


def check_block(
    rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]
) -> tuple[list[np.ndarray], list[np.ndarray], bool, int]:
    """Check the inputs of ``DTW.pairwise_block(rows, cols)``.

    Returns
    -------
    rows, cols : list of ndarray, shape (n_k, D)
        C-contiguous float64; ``cols is rows`` when the block is symmetric.
    symmetric : bool
        ``cols is rows`` on input: only pairs i < j need computing.
    n_dims : int
        ``D``, the same on both sides.
    """
    symmetric = cols is rows
    rows = check_series(rows, "rows")
    cols = rows if symmetric else check_series(cols, "cols")
    check_same_dims(rows[0].shape[1], cols[0].shape[1], "rows", "cols")
    return rows, cols, symmetric, rows[0].shape[1]


def check_distances(distances: np.ndarray, n: int, owner: str) -> np.ndarray:
    """The (n, n, D) distances a backend returned, checked: :class:`PluginError` (its fault, not the data's)."""
    d = np.asarray(distances)
    if d.ndim != 3 or d.shape[:2] != (n, n) or d.dtype.kind not in "biuf":
        raise PluginError(
            f"{owner} returned distances of shape {d.shape} and dtype {d.dtype}: expected a real (N, N, D) array "
            f"with N={n} series. Fix its pairwise()/pairwise_block()."
        )
    bad = ~np.isfinite(d) | (d < 0)
    if bad.any():
        i, j, k = (int(v) for v in np.argwhere(bad)[0])
        raise PluginError(
            f"{owner} returned the distance {float(d[i, j, k])!r} between series {i} and {j} in dimension {k}: "
            "expected finite, non-negative DTW distances. Fix the backend, or choose another one (dtw=numba)."
        )
    return d


def repaired(kind: str, count: int, where: str) -> None:
    """Report ``count`` repairs of ``kind`` (``"quaternion_sign_flips"``, ...) made in ``where`` (0: nothing).

    Logged at INFO on ``lfd.repairs`` and counted by the enclosing :func:`counting_repairs`.
    """
    if count > 0:
        counts = _repairs.get()
        if counts is not None:
            counts[kind] += int(count)
        _log.info("repaired %s: %d %s", where, count, kind.replace("_", " "))


@contextmanager
def counting_repairs() -> Iterator[Counter[str]]:
    """Count the :func:`repaired` calls made inside the block (this thread or task): kind -> total."""
    counts: Counter[str] = Counter()
    token = _repairs.set(counts)
    try:
        yield counts
    finally:
        _repairs.reset(token)
