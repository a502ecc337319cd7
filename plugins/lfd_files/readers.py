"""The file layouts the ``files`` source reads, and how each one is recognised.

Each reader returns :class:`lfd_files.tables.Table` objects named with lfd's
column names; units, rates and quaternion order stay as in the file (the
:class:`Layout` says what they are) and are converted in :mod:`lfd_files.tables`.

Auto-detection (``format="auto"``), by extension then content:

- ``.csv``, ``.tsv``: ``csv`` (a ``.txt`` file needs ``format="csv"``: folders hold README.txt files).
- ``.mat``: ``baxter_valve`` (a struct array ``s`` with a ``Data0`` field; anything else is an error).
- ``.npz``: ``tud_franka`` when it holds ``training_traj`` and ``training_ori``, else ``npy``.
- ``.npy``: ``robottasks9`` when the array is ``(N, n, 7)`` with positions beyond 3 in
  magnitude (no table-top arm reaches 3 m: those are RoboTasks9's centimetres), else ``npy``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfd.errors import DataError
from lfd_files.csvfile import read_csv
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
_CM_EVIDENCE = 3.0  # |position| above this cannot be metres of a table-top arm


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
        return read_csv(path, columns)
    if fmt == "baxter_valve" or (fmt == "auto" and suffix == ".mat"):
        return _read_baxter(path, columns)
    if fmt in ("npy", "robottasks9", "tud_franka") or (fmt == "auto" and suffix in (".npy", ".npz")):
        return _read_numpy(path, fmt, columns)
    raise DataError(
        f"File {str(path)!r} has an unknown extension {path.suffix!r}: expected one of {list(EXTENSIONS)}, "
        f"received {path.name!r}. Rename it, or set source.format to one of {list(LAYOUTS)}."
    )


def _named(path: Path, fmt: str, n_columns: int, columns: Sequence[str] | None) -> list[str]:
    """The column names to use: the override, else the layout's; their number must match."""
    names = list(columns) if columns is not None else list(LAYOUTS[fmt].columns)
    if len(names) != n_columns:
        raise DataError(
            f"File {str(path)!r} ({fmt}) has {n_columns} columns but {len(names)} names: expected one name per "
            f"column, received {names}. Pass source.columns=[...] with {n_columns} names (e.g. "
            f"{list(XYZW)} plus 't', 'gripper', ...)."
        )
    return names


def _corrupt(path: Path, what: str, exc: Exception) -> DataError:
    return DataError(
        f"File {str(path)!r} cannot be read as {what}: expected a valid file, received an error "
        f"({type(exc).__name__}: {exc}). Re-export or re-download the file, or remove it from the folder."
    )


def _load_numpy(path: Path) -> np.ndarray | dict[str, np.ndarray]:
    """``np.load`` without pickle; an npz becomes a plain dict of arrays."""
    try:
        with open(path, "rb") as fh:
            magic = fh.read(6)
            if magic != b"\x93NUMPY" and not magic.startswith(b"PK"):  # np.load would try it as a pickle
                raise ValueError(f"no .npy or .npz signature (first bytes {magic!r})")
            fh.seek(0)
            loaded = np.load(fh, allow_pickle=False)
            if isinstance(loaded, np.lib.npyio.NpzFile):
                with loaded:
                    return {key: loaded[key] for key in loaded.files}
            return loaded
    except ValueError as exc:
        if "allow_pickle" in str(exc):
            raise DataError(
                f"File {str(path)!r} holds Python objects (a pickled array): expected plain numeric arrays, "
                "received an object array. lfd never unpickles data files; save it with a numeric dtype "
                "(np.save(path, np.asarray(x, dtype=float)))."
            ) from exc
        raise _corrupt(path, "a numpy file", exc) from exc
    except Exception as exc:  # truncated or foreign bytes: numpy raises several types
        raise _corrupt(path, "a numpy file", exc) from exc


def _read_numpy(path: Path, fmt: str, columns: Sequence[str] | None) -> list[Table]:
    loaded = _load_numpy(path)
    if isinstance(loaded, dict):
        if fmt == "tud_franka" or (fmt == "auto" and {"training_traj", "training_ori"} <= set(loaded)):
            return [_read_tud(path, loaded, columns)]
        if fmt == "robottasks9":
            raise DataError(
                f"File {str(path)!r} is an npz archive: expected a robottasks9 .npy array (N, n, 7), received "
                f"keys {sorted(loaded)}. Set source.format=npy (or auto) for generic npz archives."
            )
        return [t for key in loaded for t in _array_tables(path, "npy", loaded[key], columns, f"#{key}")]
    if fmt == "tud_franka":
        raise DataError(
            f"File {str(path)!r} is a single .npy array: expected a tud_franka .npz archive with keys "
            "training_traj, training_ori, training_gripper, received an array. Set source.format=auto."
        )
    if fmt == "auto":
        stack7 = loaded.ndim == 3 and loaded.shape[-1] == 7 and np.issubdtype(loaded.dtype, np.number)
        centimetres = stack7 and np.nanmax(np.abs(loaded[..., :3]), initial=0.0) > _CM_EVIDENCE
        fmt = "robottasks9" if centimetres else "npy"
    return _array_tables(path, fmt, loaded, columns, "")


def _array_tables(path: Path, fmt: str, array: np.ndarray, columns: Sequence[str] | None, key: str) -> list[Table]:
    """Tables from a (n, C) array (one recording) or a (N, n, C) array (N recordings)."""
    if array.ndim not in (2, 3) or not np.issubdtype(array.dtype, np.number):
        raise DataError(
            f"File {str(path)!r}{key} has an unknown layout: expected a numeric array of shape (n, 7) or "
            f"(N, n, 7), received {array.dtype} {array.shape}. Save one recording per row block as "
            "(n, columns) or a stack (N, n, columns), and name the columns with source.columns=[...]."
        )
    names = _named(path, fmt, array.shape[-1], columns)
    data = np.asarray(array, dtype=np.float64)
    if data.ndim == 2:
        return [Table(f"{path.name}{key}", str(path), fmt, 0, names, data)]
    return [Table(f"{path.name}{key}#{i}", str(path), fmt, i, names, demo) for i, demo in enumerate(data)]


def _read_tud(path: Path, arrays: dict[str, np.ndarray], columns: Sequence[str] | None) -> Table:
    """TU Delft ILoSA/GILoSA ``last.npz``: separate position, quaternion and width arrays."""
    if not {"training_traj", "training_ori"} <= set(arrays):
        raise DataError(
            f"File {str(path)!r} (tud_franka) lacks training_traj or training_ori: expected an ILoSA/GILoSA "
            f"demonstration archive, received keys {sorted(arrays)}. Set source.format=auto or npy."
        )
    parts = [("training_traj", 3), ("training_ori", 4)]
    if "training_gripper" in arrays:
        parts.append(("training_gripper", 1))
    n = len(arrays["training_traj"])
    for key, width in parts:
        shape = arrays[key].shape
        if shape != (n, width) or n == 0:
            raise DataError(
                f"File {str(path)!r} (tud_franka) has {key} of shape {shape}: expected (T, {width}) with the "
                f"same T as training_traj (T = {n} > 0). Check that it is an ILoSA/GILoSA demonstration file."
            )
    blocks = [arrays[key] for key, _ in parts if key in arrays]
    data = np.hstack(blocks).astype(np.float64)
    default = LAYOUTS["tud_franka"].columns[: data.shape[1]]
    names = _named(path, "tud_franka", data.shape[1], columns if columns is not None else default)
    return Table(path.name, str(path), "tud_franka", 0, names, data)


def _read_baxter(path: Path, columns: Sequence[str] | None) -> list[Table]:
    """Baxter valve demos: ``s`` (1, N) struct, ``s[n].Data0`` (8, n) = t, xyz, qw qx qy qz."""
    import scipy.io  # heavy: only when a .mat file is read

    try:
        mat = scipy.io.loadmat(str(path))
    except Exception as exc:  # scipy raises several types for foreign bytes
        raise _corrupt(path, "a MATLAB .mat file", exc) from exc
    s = mat.get("s")
    if not (isinstance(s, np.ndarray) and s.dtype.names and "Data0" in s.dtype.names):
        keys = sorted(k for k in mat if not k.startswith("__"))
        raise DataError(
            f"File {str(path)!r} has an unknown .mat layout: expected a struct array 's' with a 'Data0' field "
            f"(the baxter_valve layout), received variables {keys}. Export the demonstrations as CSV "
            "(t, x, y, z, qx, qy, qz, qw) or as a numpy array."
        )
    tables = []
    for i, demo in enumerate(s.ravel()):
        data0 = np.atleast_2d(np.asarray(demo["Data0"], dtype=np.float64))
        names = _named(path, "baxter_valve", data0.shape[0], columns)
        tables.append(Table(f"{path.name}#{i}", str(path), "baxter_valve", i, names, data0.T.copy()))
    return tables
