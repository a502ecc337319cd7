"""The input checks every stage and the pipeline share, with errors that name the input and the sample.

- Recordings (:func:`check_recordings`, :func:`check_stream`, :func:`streams_for_arm`):
  what every source calls on what it loaded and what the pipeline calls before learning.
  Nothing here repairs data silently: the only repair (sign-continuity of
  quaternions) is not a repair of wrong data but a choice between two equal representations.
- DTW inputs (:func:`check_series`, :func:`check_pair`, :func:`check_block`, :func:`check_cost`):
  what every DTW backend calls before it computes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd.errors import DataError
from lfd.maths.dtw import COSTS, check_cost
from lfd.types import ArmStream, Recording

__all__ = [
    "MIN_SAMPLES",
    "QUATERNION_NORM_TOLERANCE",
    "check_stream",
    "check_recordings",
    "streams_for_arm",
    "COSTS",
    "check_cost",
    "check_series",
    "check_pair",
    "check_same_dims",
    "check_block",
]

MIN_SAMPLES = 5
QUATERNION_NORM_TOLERANCE = 0.05


def check_stream(stream: ArmStream, where: str) -> None:
    """Raise :class:`DataError` when an arm stream cannot be learned from.

    Parameters
    ----------
    stream : ArmStream
    where : str
        ``"recording 'x.csv', arm 'left'"``: goes into the message.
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


def check_recordings(recordings: Sequence[Recording]) -> None:
    """Check every arm stream of every recording (see :func:`check_stream`)."""
    for rec in recordings:
        for arm, stream in rec.arms.items():
            check_stream(stream, f"Recording {rec.name!r}, arm {arm!r},")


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

    Raises
    ------
    DataError
        Not 2-D, empty, different ``D`` between series, NaN or inf.
    """
    if len(series) == 0:
        raise DataError(
            f"DTW received no {name}: expected at least one (n, D) array, received an empty "
            "list. Pass at least one series."
        )
    out: list[np.ndarray] = []
    for k, s in enumerate(series):
        where = f"DTW {name}[{k}]"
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
