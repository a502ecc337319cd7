"""From a named numeric table to lfd's arm streams: the one place where units convert.

Every layout reader (:mod:`lfd_files.readers`) turns its file into :class:`Table` objects:
a float array ``(n, C)`` whose ``C`` columns carry lfd's column names. This module
interprets those names, so all layouts share one set of rules:

=================  ==========================================================================
column name        meaning
=================  ==========================================================================
``t``              time in seconds; without it, ``t = index / rate_hz`` (``t_s`` says the unit)
``x, y, z``        position, in the source's ``units`` (required); ``x_m``, ``x_cm``, ``x_mm``
                   state them (one unit for all; :func:`split_units`)
``qx, qy, qz, qw`` orientation quaternion, any column order (required; converted to scalar-last)
``gripper``        1 (or ``true``) while gripping, 0 (or ``false``) while open
``gripper_width``  finger opening in ``units``; gripping while below ``gripper_threshold`` metres
``joint_<k>``      joint angle ``k`` in radians (``joint_0, joint_1, ...``)
``_<anything>``    ignored on purpose (name a column ``_note`` to skip it)
``cov_<a>_<b>``    ignored: the covariance columns of lfd's CSV export (:mod:`lfd.io.export_files`)
=================  ==========================================================================

Any other name is an error that lists the known names: guessing what ``quat_w`` or
``pos1`` means would risk a silent misreading. (A CSV's ``arm`` column is split off by
the CSV reader before the table gets here.)
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfd.checks import QUATERNION_NORM_TOLERANCE, repaired
from lfd.errors import DataError
from lfd.quaternion import make_continuous
from lfd.types import ArmStream

POSITION = ("x", "y", "z")
QUATERNION = ("qx", "qy", "qz", "qw")
NAMES = ("t", *POSITION, *QUATERNION, "gripper", "gripper_width")
KNOWN = (*NAMES, "joint_<k>", "_<ignored>")  # as listed in error messages
UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001}
#: a quaternion whose norm is off by more than this is counted as renormalised (a repair); closer to 1 it is
#: still normalised, silently: text with 10 digits is unit to ~1e-10, and that is rounding, not damage
RENORMALISED_BEYOND = 1e-6
_JOINT = re.compile(r"^joint_(\d+)$")


@dataclass
class Table:
    """One recording's samples as read from a file, before any conversion.

    Attributes
    ----------
    name : str
        The recording's name (``"pouring.npy#3"``).
    file : str
        The file it came from.
    format : str
        The layout it was read with (``"robottasks9"``).
    index : int
        Position of this recording inside its file (0 for one-recording files).
    columns : list of str, length C
        lfd column names (see the module docstring).
    data : ndarray, shape (n, C)
    arms : ndarray of str, shape (n,), optional
        Per-row arm label (the long CSV format); None means one arm for the whole table.
    why : str
        How the reader chose the layout (``"source.format=npy"``, ``"the .csv extension: ..."``).
    """

    name: str
    file: str
    format: str
    index: int
    columns: list[str]
    data: np.ndarray
    arms: np.ndarray | None = None
    why: str = ""


def relabel_quaternion(columns: Sequence[str], order: str) -> list[str]:
    """Rename the four quaternion columns, in file order, as ``order`` says.

    Parameters
    ----------
    columns : list of str
    order : {"auto", "xyzw", "wxyz"}
        ``"auto"`` keeps the names; ``"xyzw"`` / ``"wxyz"`` state what the four
        ``q*`` columns hold, left to right.
    """
    columns = list(columns)
    if order == "auto":
        return columns
    where = [i for i, c in enumerate(columns) if c in QUATERNION]
    if len(where) == 4:
        for i, name in zip(where, ("qx", "qy", "qz", "qw") if order == "xyzw" else ("qw", "qx", "qy", "qz")):
            columns[i] = name
    return columns


def split_units(table: Table, columns: Sequence[str]) -> tuple[list[str], str | None]:
    """Column names with their units taken off, and the position unit they state (None: none stated).

    ``t_s`` is ``t`` in seconds; ``x_m``, ``y_cm``, ``gripper_width_mm`` are positions (and widths)
    in metres, centimetres or millimetres, one unit for all of them; ``cov_<a>_<b>[_unit]``
    columns (the covariance of lfd's CSV export) are ignored, as ``_`` columns are.

    Raises
    ------
    DataError
        The names state two position units.
    """
    out, units = [], {}
    for c in columns:
        base, _, unit = c.rpartition("_")
        if c.startswith("cov_"):
            out.append(f"_{c}")
        elif c == "t_s":
            out.append("t")
        elif base in (*POSITION, "gripper_width") and unit in UNIT_SCALE:
            out.append(base)
            units[c] = unit
        else:
            out.append(c)
    stated = sorted(set(units.values()))
    if len(stated) > 1:
        raise DataError(
            f"File {table.file!r} ({table.format}) names its positions in several units {stated} "
            f"({', '.join(units)}): expected one unit for x, y, z (and gripper_width). Rename the columns to one "
            "unit, e.g. x_m, y_m, z_m."
        )
    return out, (stated[0] if stated else None)


def _check_columns(table: Table, columns: Sequence[str]) -> None:
    """Raise :class:`DataError` for unknown, duplicated or missing column names."""
    unknown = [c for c in columns if c not in NAMES and not _JOINT.match(c) and not c.startswith("_")]
    if unknown:
        raise DataError(
            f"File {table.file!r} ({table.format}) has unknown column(s) {unknown}: expected names among "
            f"{list(KNOWN)}, received columns {list(columns)}. Rename the columns, prefix the ones to skip "
            "with '_', or pass source.columns=[...] with one name per column."
        )
    repeated = sorted({c for c in columns if columns.count(c) > 1 and not c.startswith("_")})
    if repeated:
        raise DataError(
            f"File {table.file!r} ({table.format}) names column(s) {repeated} more than once: expected each "
            f"name once, received columns {list(columns)}. Rename the duplicates or prefix them with '_'."
        )
    missing = [c for c in (*POSITION, *QUATERNION) if c not in columns]
    if missing:
        raise DataError(
            f"File {table.file!r} ({table.format}) has no column(s) {missing}: expected x, y, z, qx, qy, qz, qw "
            f"(any order), received columns {list(columns)}. Name the pose columns in the header or pass "
            "source.columns=[...]; for position-only data add constant columns qx=qy=qz=0, qw=1."
        )


def _gripper(table: Table, cols: dict[str, int], data: np.ndarray, scale: float, threshold: float) -> np.ndarray | None:
    """Boolean gripping channel ``(n,)`` from a ``gripper`` or ``gripper_width`` column."""
    if "gripper" in cols:
        values = data[:, cols["gripper"]]
        bad = ~np.isin(values, (0.0, 1.0))
        if bad.any():
            row = int(np.argmax(bad))
            raise DataError(
                f"File {table.file!r} ({table.format}), recording {table.name!r}: the 'gripper' column holds "
                f"{float(values[row])!r} at sample {row}: expected 1/true (gripping) or 0/false (open). Fix the value, "
                "or name the column 'gripper_width' if it holds the finger opening."
            )
        return values == 1.0
    if "gripper_width" in cols:
        width = data[:, cols["gripper_width"]] * scale
        if not np.isfinite(width).all():
            row = int(np.argmax(~np.isfinite(width)))
            raise DataError(
                f"File {table.file!r} ({table.format}), recording {table.name!r}: 'gripper_width' is not finite "
                f"at sample {row}: expected a width in the source's units, received {float(width[row])!r}. "
                "Drop or interpolate the broken samples."
            )
        return width < threshold
    return None


def to_streams(
    table: Table, columns: Sequence[str], *, scale: float, rate_hz: float, default_arm: str, gripper_threshold: float
) -> dict[str, ArmStream]:
    """Convert a table to one :class:`ArmStream` per arm: metres, seconds, scalar-last.

    Parameters
    ----------
    table : Table
    columns : list of str, length C
        The names to interpret the columns by (the table's own, or the user's override).
    scale : float
        Metres per position unit (0.01 for centimetres).
    rate_hz : float
        Sampling rate used when there is no ``t`` column.
    default_arm : str
        The arm of a table without per-row arm labels.
    gripper_threshold : float
        Metres; ``gripper_width`` below it means gripping.

    Returns
    -------
    dict of str to ArmStream
        Quaternions normalised where they are within the validation tolerance of unit
        norm (far-off ones are left for :func:`lfd.checks.check_recordings` to report)
        and made sign-continuous.
    """
    _check_columns(table, columns)
    if not len(table.data):
        raise DataError(
            f"File {table.file!r} ({table.format}), recording {table.name!r}, holds no samples: expected at least "
            "one sample per recording, received 0. Remove the recording, or re-export it."
        )
    cols = {c: i for i, c in enumerate(columns)}
    arms = [default_arm] if table.arms is None else list(dict.fromkeys(table.arms.tolist()))  # first appearance
    streams: dict[str, ArmStream] = {}
    for arm in arms:
        data = table.data if table.arms is None else table.data[table.arms == arm]
        n = len(data)
        t = data[:, cols["t"]] if "t" in cols else np.arange(n) / rate_hz
        position = data[:, [cols[c] for c in POSITION]] * scale
        quat = data[:, [cols[c] for c in QUATERNION]]
        with np.errstate(over="ignore", invalid="ignore"):  # huge values: reported by the checks, not warned
            norms = np.linalg.norm(quat, axis=1, keepdims=True)
        near_unit = np.abs(norms - 1.0) <= QUATERNION_NORM_TOLERANCE  # NaN compares False: left as is
        where = f"file {table.file!r}, recording {table.name!r}, arm {arm!r}"
        off = near_unit[:, 0] & (np.abs(norms[:, 0] - 1.0) > RENORMALISED_BEYOND)  # rounding is not a repair
        repaired("quaternions_renormalised", int(np.count_nonzero(off)), where)
        quat = np.where(near_unit, quat / np.where(near_unit, norms, 1.0), quat)
        continuous = make_continuous(quat)
        flipped = np.any(continuous != quat, axis=1)  # a flipped sample differs in every non-zero component
        repaired("quaternion_sign_flips", int(np.count_nonzero(flipped)), where)
        joint_cols = sorted((int(m.group(1)), i) for c, i in cols.items() if (m := _JOINT.match(c)))
        joints = data[:, [i for _, i in joint_cols]] if joint_cols else None
        streams[arm] = ArmStream(
            t=t,
            pose=np.hstack([position, continuous]),
            gripper=_gripper(table, cols, data, scale, gripper_threshold),
            joints=joints,
        )
    return streams
