"""What a file's positions say about their units: the evidence auto-detection uses, or a refusal.

lfd never guesses silently. Two rules, both on positions (NaN rows are ignored here and
reported later by :func:`lfd.checks.check_recordings`):

- :func:`detect_stack`: an ``(N, n, 7)`` ``.npy`` stack read with ``format=auto`` is

  - **metres** (the generic ``npy`` layout, x-first quaternions) when every coordinate is within
    :data:`REACH` (3) of the origin;
  - **RoboTasks9 centimetres** (``robottasks9``, w-first quaternions, 60 Hz) when every sample
    lies more than 3 and at most :data:`CM_REACH` (300) units from the origin: no table-top arm
    reaches 3 m, and none holds its hand within 3 cm of its base;
  - **ambiguous** otherwise (say, metres with one far outlier, or millimetres): refused, with
    the options that decide it (``source.format``, ``source.units``, ``source.quaternion``).

- :func:`check_reach`: with ``units=auto`` the layout's units are assumed, so a recording
  whose positions would then lie beyond 3 m (centimetres or millimetres read as metres) is
  refused, naming ``source.units``. An explicit ``source.units`` is taken as stated.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lfd.errors import DataError
from lfd_files.tables import POSITION, Table

REACH = 3.0  # metres (or file units for metres layouts): no table-top arm's hand gets this far
CM_REACH = 300.0  # the same reach in centimetres


def detect_stack(path: Path, array: np.ndarray) -> tuple[str, str]:
    """The layout of a numeric array read from a ``.npy`` file with ``format=auto``.

    Parameters
    ----------
    path : Path
        For the messages.
    array : ndarray, shape (n, C) or (N, n, C)
        Real numbers (the reader has checked the dtype).

    Returns
    -------
    (str, str)
        ``("npy" | "robottasks9", why)``: the layout and the evidence, in words.
    """
    shape = tuple(array.shape)
    if not (array.ndim == 3 and shape[-1] == 7):
        return "npy", f".npy array of shape {shape}, not an (N, n, 7) stack: the generic npy layout"
    pos = np.asarray(array[..., :3], dtype=np.float64)
    rows = np.isfinite(pos).all(axis=-1)  # (N, n): samples with a NaN or inf coordinate do not vote
    largest = float(np.abs(pos).max(axis=-1).max(where=rows, initial=0.0))
    if largest <= REACH:
        return "npy", (
            f".npy (N, n, 7) stack {shape} whose coordinates all lie within {REACH:g} of the origin (largest "
            f"{largest:.4g}): metres, the generic npy layout"
        )
    with np.errstate(over="ignore"):  # 1e300 squared is inf: beyond any reach, as it should be
        norms = np.sqrt(np.einsum("...i,...i->...", pos, pos))[rows]
    near, far = int((norms <= REACH).sum()), int((norms > CM_REACH).sum())
    if near == 0 and far == 0:
        return "robottasks9", (
            f".npy (N, n, 7) stack {shape} with every sample {norms.min():.4g} to {norms.max():.4g} units from the "
            f"origin: centimetres (no table-top arm reaches {REACH:g} m, none holds its hand within {REACH:g} cm of "
            "its base), the RoboTasks9 layout"
        )
    raise DataError(
        f"File {str(path)!r} holds an (N, n, 7) stack {shape} whose units cannot be told: {near} of {len(norms)} "
        f"samples lie within {REACH:g} units of the origin (metres?), {len(norms) - near - far} lie {REACH:g} to "
        f"{CM_REACH:g} units away (centimetres?), {far} farther (millimetres?); largest |coordinate| {largest:.4g}. "
        f"Expected every sample within {REACH:g} units (metres: the generic npy layout, x-first quaternions) or "
        f"every sample {REACH:g} to {CM_REACH:g} units away (RoboTasks9 centimetres, w-first quaternions). lfd does "
        "not guess: say what the file holds, with source.format=npy source.units=m|cm|mm "
        "source.quaternion=xyzw|wxyz, or source.format=robottasks9 (centimetres, w-first, 60 Hz). A metres "
        "recording with a far outlier is broken: check the samples beyond 3 units first."
    )


def check_reach(table: Table, columns: Sequence[str], units: str, scale: float) -> None:
    """Refuse a table whose positions, in the layout's ``units``, would lie beyond :data:`REACH` metres.

    Parameters
    ----------
    table : Table
    columns : list of str
        The names the columns are read by.
    units : str
        The units assumed (the layout's: ``units=auto``).
    scale : float
        Metres per unit.
    """
    cols = [list(columns).index(c) for c in POSITION if c in columns]
    if len(cols) != len(POSITION) or not len(table.data):
        return  # missing columns are reported by lfd_files.tables
    with np.errstate(over="ignore"):
        pos = np.abs(table.data[:, cols] * scale)
    pos[~np.isfinite(pos)] = 0.0
    row = int(np.argmax(pos.max(axis=1)))
    largest = float(pos[row].max())
    if largest > REACH:
        raise DataError(
            f"File {table.file!r} ({table.format}), recording {table.name!r}: a position reaches "
            f"{largest / scale:.4g} {units} at sample {row}, {largest:.4g} m read as {units!r} (the layout's units): "
            f"beyond {REACH:g} m, which no table-top arm reaches. Expected positions within {REACH:g} m of the "
            "base. lfd does not guess the units: state them with source.units=cm or source.units=mm (or "
            "source.units=m if these really are metres in a larger frame)."
        )
