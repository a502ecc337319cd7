"""The file layouts the ``files`` source reads, and how each one is recognised.

Each reader returns :class:`lfd_files.tables.Table` objects named with lfd's
column names; units, rates and quaternion order stay as in the file (the
:class:`Layout` says what they are) and are converted in :mod:`lfd_files.tables`.
Every table carries ``why``: how its layout was chosen, in words. The source logs it
(logger ``lfd.files``) and keeps it in each recording's ``meta["detected"]``.

Auto-detection (``format="auto"``), by extension then content:

- ``.csv``, ``.tsv``: ``csv`` (a ``.txt`` file needs ``format="csv"``: folders hold README.txt files).
- ``.mat``: ``baxter_valve`` (a struct array ``s`` with a ``Data0`` field; anything else is an error).
- ``.npz``: ``tud_franka`` when it holds ``training_traj`` and ``training_ori``, else ``npy``.
- ``.npy``: ``robottasks9`` when the array is an ``(N, n, 7)`` stack whose every sample lies 3 to
  300 units from the origin (centimetres), ``npy`` when every coordinate is within 3 (metres);
  anything in between is refused as ambiguous (see :mod:`lfd_files.detect`).

What the bytes may hold is checked before anything is loaded: real numeric arrays only
(no pickles, complex numbers, booleans, text or records), present in full, and within
:mod:`lfd_files.limits` (see :mod:`lfd_files.npyfile` and :mod:`lfd_files.matfile`). A file
that holds no recording (an empty archive, a ``(0, n, C)`` stack, an empty struct) is an error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfd.errors import DataError
from lfd_files.csvfile import read_csv
from lfd_files.detect import detect_stack
from lfd_files.matfile import load_variable
from lfd_files.npyfile import NpzArchive, load_npy, refuse_dtype, signature
from lfd_files.tables import Table

XYZW = ("x", "y", "z", "qx", "qy", "qz", "qw")
WXYZ = ("x", "y", "z", "qw", "qx", "qy", "qz")


@dataclass(frozen=True)
class Layout:
    """What a file layout holds when the file itself does not say.

    Attributes
    ----------
    extensions : tuple of str
        File name endings read from a folder.
    units : str
        Position units ("m", "cm", "mm").
    rate_hz : float
        Sampling rate when there is no time column.
    columns : tuple of str
        Column names in file order (a CSV's header replaces them).
    """

    extensions: tuple[str, ...]
    units: str
    rate_hz: float
    columns: tuple[str, ...]


LAYOUTS: dict[str, Layout] = {
    # (9, 1000, 7) per task: px py pz qw qx qy qz, centimetres, 60 Hz (SOURCE.md)
    "robottasks9": Layout((".npy",), "cm", 60.0, WXYZ),
    # s[n].Data0 (8, 200): t, xyz (m), qw qx qy qz, dt = 0.1 s
    "baxter_valve": Layout((".mat",), "m", 10.0, ("t", *WXYZ)),
    # training_traj (T, 3) m, training_ori (T, 4) w-first, training_gripper (T, 1) width in m, 10 Hz
    "tud_franka": Layout((".npz",), "m", 10.0, (*WXYZ, "gripper_width")),
    # one recording per file, the header names the columns
    "csv": Layout((".csv", ".tsv"), "m", 100.0, XYZW),
    # generic (n, C) or (N, n, C) arrays
    "npy": Layout((".npy", ".npz"), "m", 100.0, XYZW),
}
FORMATS = ("auto", *LAYOUTS)
EXTENSIONS = tuple(sorted({e for layout in LAYOUTS.values() for e in layout.extensions}))
_TUD_KEYS = ("training_traj", "training_ori")
_BAXTER = "a struct array 's' with a 'Data0' field (the baxter_valve layout)"


def read_file(path: Path, fmt: str, columns: Sequence[str] | None) -> list[Table]:
    """Read every recording in one file.

    Parameters
    ----------
    path : Path
    fmt : str
        One of :data:`FORMATS`.
    columns : list of str, optional
        Column names overriding the layout's (or the CSV header's).

    An explicit ``fmt`` reads the file whatever its name; ``"auto"`` goes by the extension.
    """
    suffix = path.suffix.lower()
    if fmt == "csv" or (fmt == "auto" and suffix in LAYOUTS["csv"].extensions):
        why = "source.format=csv" if fmt == "csv" else f"the {suffix} extension: one CSV recording"
        return read_csv(path, columns, why)
    if fmt == "baxter_valve" or (fmt == "auto" and suffix == ".mat"):
        return _read_baxter(path, columns, fmt)
    if fmt in ("npy", "robottasks9", "tud_franka") or (fmt == "auto" and suffix in (".npy", ".npz")):
        return _read_numpy(path, fmt, columns)
    raise DataError(
        f"File {str(path)!r} has an unknown extension {path.suffix!r}: expected one of {list(EXTENSIONS)}, "
        f"received {path.name!r}. Rename it, or set source.format to one of {list(LAYOUTS)}."
    )


def _named(path: Path, fmt: str, n_columns: int, columns: Sequence[str] | None, where: str = "") -> list[str]:
    """The column names to use: the override, else the layout's; their number must match."""
    names = list(columns) if columns is not None else list(LAYOUTS[fmt].columns)
    if len(names) != n_columns:
        raise DataError(
            f"File {str(path)!r} ({fmt}){where} has {n_columns} columns but {len(names)} names: expected one name "
            f"per column, received {names}. Pass source.columns=[...] with {n_columns} names (e.g. "
            f"{list(XYZW)} plus 't', 'gripper', ...)."
        )
    return names


def _read_numpy(path: Path, fmt: str, columns: Sequence[str] | None) -> list[Table]:
    if signature(path) == "npz":
        with NpzArchive(path) as archive:
            if fmt == "tud_franka" or (fmt == "auto" and set(_TUD_KEYS) <= set(archive.keys)):
                why = (
                    "source.format=tud_franka"
                    if fmt == "tud_franka"
                    else (".npz archive holding training_traj and training_ori: the tud_franka (ILoSA/GILoSA) layout")
                )
                return [_read_tud(path, archive, columns, why)]
            if fmt == "robottasks9":
                raise DataError(
                    f"File {str(path)!r} is an npz archive: expected a robottasks9 .npy array (N, n, 7), received "
                    f"keys {sorted(archive.keys)}. Set source.format=npy (or auto) for generic npz archives."
                )
            if not archive.keys:
                raise DataError(
                    f"File {str(path)!r} is an empty .npz archive: expected at least one array (one recording "
                    "(n, C) or a stack (N, n, C)), received none. Remove the file, or re-export the recordings."
                )
            arrays = archive.load(archive.keys)
        why = "source.format=npy" if fmt == "npy" else ".npz archive without training_traj: generic arrays (npy)"
        return [t for key in arrays for t in _array_tables(path, "npy", arrays[key], columns, key, why)]
    if fmt == "tud_franka":
        raise DataError(
            f"File {str(path)!r} is a single .npy array: expected a tud_franka .npz archive with keys "
            "training_traj, training_ori, training_gripper, received an array. Set source.format=auto."
        )
    array = load_npy(path)
    _check_shape(path, None, array)
    fmt, why = detect_stack(path, array) if fmt == "auto" else (fmt, f"source.format={fmt}")
    return _array_tables(path, fmt, array, columns, None, why)


def _check_shape(path: Path, key: str | None, array: np.ndarray) -> None:
    """Refuse arrays that are neither one recording (n, C) nor a non-empty stack (N, n, C)."""
    label = f"File {str(path)!r}" + (f", array {key!r}," if key is not None else "")
    expected = "expected a real numeric array of shape (n, C) (one recording) or (N, n, C) (a stack of N)"
    if array.ndim not in (2, 3):
        received = "a single number (a 0-d array)" if array.ndim == 0 else f"a {array.ndim}-d array {array.shape}"
        fix = " Reshape it to (n, C) (x.reshape(-1, 7) for 7 columns)." if array.ndim == 1 else ""
        raise DataError(
            f"{label} has an unknown layout: {expected}, received {received}.{fix} Save one recording as "
            "(n, columns) or a stack as (N, n, columns), and name the columns with source.columns=[...]."
        )
    empty = [name for name, size in zip(("N", "n", "C")[3 - array.ndim :], array.shape) if size == 0]
    if empty:
        what = {"N": "a stack of 0 recordings", "n": "recordings of 0 samples", "C": "samples of 0 columns"}[empty[0]]
        raise DataError(
            f"{label} holds {what} (shape {array.shape}): {expected} with N, n, C >= 1. Remove the file, or "
            "re-export the recordings."
        )


def _array_tables(
    path: Path, fmt: str, array: np.ndarray, columns: Sequence[str] | None, key: str | None, why: str
) -> list[Table]:
    """Tables from a (n, C) array (one recording) or a (N, n, C) array (N recordings)."""
    _check_shape(path, key, array)
    suffix = "" if key is None else f"#{key}"
    names = _named(path, fmt, array.shape[-1], columns, "" if key is None else f", array {key!r},")
    data = np.asarray(array, dtype=np.float64)
    if data.ndim == 2:
        return [Table(f"{path.name}{suffix}", str(path), fmt, 0, names, data, why=why)]
    return [Table(f"{path.name}{suffix}#{i}", str(path), fmt, i, names, demo, why=why) for i, demo in enumerate(data)]


def _read_tud(path: Path, archive: NpzArchive, columns: Sequence[str] | None, why: str) -> Table:
    """TU Delft ILoSA/GILoSA ``last.npz``: separate position, quaternion and width arrays."""
    if not set(_TUD_KEYS) <= set(archive.keys):
        raise DataError(
            f"File {str(path)!r} (tud_franka) lacks training_traj or training_ori: expected an ILoSA/GILoSA "
            f"demonstration archive, received keys {sorted(archive.keys)}. Set source.format=auto or npy."
        )
    parts = [("training_traj", 3), ("training_ori", 4)]
    if "training_gripper" in archive.keys:
        parts.append(("training_gripper", 1))
    arrays = archive.load([key for key, _ in parts])  # the other members are never inflated
    shape = arrays["training_traj"].shape
    n = shape[0] if shape else 0
    if n == 0:
        raise DataError(
            f"File {str(path)!r} (tud_franka) holds no samples: expected training_traj of shape (T, 3) with "
            f"T >= 1, received shape {shape}. Remove the file, or check that it is an ILoSA/GILoSA demonstration."
        )
    for key, width in parts:
        shape = arrays[key].shape
        if shape != (n, width):
            raise DataError(
                f"File {str(path)!r} (tud_franka) has {key} of shape {shape}: expected (T, {width}) with the "
                f"same T as training_traj (T = {n}). Check that it is an ILoSA/GILoSA demonstration file."
            )
    data = np.hstack([arrays[key] for key, _ in parts]).astype(np.float64)
    default = LAYOUTS["tud_franka"].columns[: data.shape[1]]
    names = _named(path, "tud_franka", data.shape[1], columns if columns is not None else default)
    return Table(path.name, str(path), "tud_franka", 0, names, data, why=why)


def _read_baxter(path: Path, columns: Sequence[str] | None, fmt: str) -> list[Table]:
    """Baxter valve demos: ``s`` (1, N) struct, ``s[n].Data0`` (8, n) = t, xyz, qw qx qy qz."""
    s = load_variable(path, "s", _BAXTER)
    if not (isinstance(s, np.ndarray) and s.dtype.names and "Data0" in s.dtype.names):
        fields = list(s.dtype.names or ()) if isinstance(s, np.ndarray) else []
        raise DataError(
            f"File {str(path)!r} has an unknown .mat layout: expected {_BAXTER}, received a struct 's' with "
            f"fields {fields}. Export the demonstrations as CSV (t, x, y, z, qx, qy, qz, qw) or as a numpy array."
        )
    if s.size == 0:
        raise DataError(
            f"File {str(path)!r} (baxter_valve) holds no demonstrations: expected a struct array 's' of N >= 1 "
            f"elements, received shape {s.shape}. Remove the file, or re-export the demonstrations."
        )
    why = "source.format=baxter_valve" if fmt == "baxter_valve" else f".mat file with {_BAXTER}"
    tables = []
    for i, demo in enumerate(s.ravel()):
        name = f"{path.name}#{i}"
        raw = demo["Data0"]
        label = f"File {str(path)!r} (baxter_valve), recording {name!r} (s({i + 1}).Data0)"
        if not isinstance(raw, np.ndarray) or raw.dtype.hasobject or raw.dtype.names or raw.ndim > 2:
            what = type(raw).__name__ if not isinstance(raw, np.ndarray) else f"{raw.dtype} {raw.shape}"
            raise DataError(
                f"{label} holds {what}: expected a real numeric matrix of 8 rows (t, x, y, z, qw, qx, qy, qz) by "
                "n samples, not a cell array, a struct or a sparse matrix. Re-export it as a full double matrix."
            )
        refuse_dtype(label, raw.dtype)
        if raw.size == 0:
            raise DataError(
                f"{label} is empty (shape {raw.shape}): expected 8 rows (t, x, y, z, qw, qx, qy, qz) by n >= 1 "
                "samples. Remove that demonstration from 's', or re-export it."
            )
        data0 = np.atleast_2d(np.asarray(raw, dtype=np.float64))
        where = f", recording {name!r} (s({i + 1}).Data0 of shape {data0.shape}, one row per column),"
        names = _named(path, "baxter_valve", data0.shape[0], columns, where)
        tables.append(Table(name, str(path), "baxter_valve", i, names, data0.T.copy(), why=why))
    return tables
