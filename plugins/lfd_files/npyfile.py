"""``.npy`` and ``.npz`` files read without trusting them: header first, then a bounded load.

Every array is judged by its header before any sample is read:

- the file's first bytes must be a ``.npy`` (``\\x93NUMPY``) or zip (``PK``) signature: anything
  else could be a pickle, and lfd never unpickles data files;
- the dtype must be real numbers (``int``, ``uint``, ``float``): object arrays (pickles),
  complex numbers (lfd never drops an imaginary part), booleans, text, dates and
  structured (record) arrays are refused with a message that names the file and the array;
- the data the header declares must be present (a truncated or forged file is refused)
  and, summed over the arrays that are read, within :func:`lfd_files.limits.max_array_bytes`.

In an ``.npz`` only the arrays asked for are read (tud_franka archives hold members lfd
does not use); a member's header is read from the zip stream, which inflates only a few
kilobytes of it.
"""

from __future__ import annotations

import math
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from lfd.errors import DataError
from lfd_files import limits

NPY_MAGIC = b"\x93NUMPY"
ZIP_MAGIC = b"PK"
_REAL_KINDS = "iuf"
_KIND_WORDS = {
    "b": ("booleans", "a pose is real-valued; convert with x.astype(float) if the values are genuinely 0/1 numbers"),
    "U": ("text", "save the numbers themselves (np.save(path, x.astype(float)))"),
    "S": ("byte strings", "save the numbers themselves (np.save(path, x.astype(float)))"),
    "M": ("dates", "save times as seconds in a float column named 't'"),
    "m": ("durations", "save times as seconds in a float column named 't'"),
    "V": ("raw bytes", "save a plain float array"),
}


@dataclass(frozen=True)
class Header:
    """What a ``.npy`` header declares.

    Attributes
    ----------
    shape : tuple of int
    dtype : numpy.dtype
    nbytes : int
        ``prod(shape) * itemsize``: the bytes the samples take once loaded.
    available : int
        Bytes present after the header (in the file, or in the zip member as declared).
    """

    shape: tuple[int, ...]
    dtype: np.dtype
    nbytes: int
    available: int

    @property
    def what(self) -> str:
        return f"a {self.dtype} array of shape {self.shape}"


def corrupt(path: Path, what: str, exc: Exception) -> DataError:
    """The refusal of a file that its reader could not parse."""
    return DataError(
        f"File {str(path)!r} cannot be read as {what}: expected a valid file, received an error "
        f"({type(exc).__name__}: {exc}). Re-export or re-download the file, or remove it from the folder."
    )


def where(path: Path, key: str | None) -> str:
    """``"File '/d/a.npz', array 'x'"`` (or the file alone)."""
    return f"File {str(path)!r}" + (f", array {key!r}" if key is not None else "")


def signature(path: Path) -> str:
    """``"npy"`` or ``"npz"`` by the first bytes; anything else is refused before numpy sees it."""
    try:
        with open(path, "rb") as fh:
            magic = fh.read(6)
    except OSError as exc:
        raise corrupt(path, "a numpy file", exc) from exc
    if magic == NPY_MAGIC:
        return "npy"
    if magic.startswith(ZIP_MAGIC):
        return "npz"
    raise corrupt(path, "a numpy file", ValueError(f"no .npy or .npz signature (first bytes {magic!r})"))


def _header(fp: IO[bytes], available_after: int) -> Header:
    """Parse the header at ``fp``'s position; ``available_after`` is the stream's length from its start."""
    version = np.lib.format.read_magic(fp)
    if version == (1, 0):
        shape, _, dtype = np.lib.format.read_array_header_1_0(fp)
    elif version == (2, 0):
        shape, _, dtype = np.lib.format.read_array_header_2_0(fp)
    else:  # 3.0 exists only for structured dtypes with non-latin-1 field names, which lfd refuses anyway
        raise ValueError(f"unsupported .npy format version {version[0]}.{version[1]} (expected 1.0 or 2.0)")
    nbytes = math.prod(shape) * dtype.itemsize
    return Header(tuple(int(d) for d in shape), dtype, nbytes, available_after - fp.tell())


def refuse_dtype(label: str, dtype: np.dtype) -> None:
    """Raise for anything but real numbers, naming the file and the array."""
    if dtype.hasobject:
        raise DataError(
            f"{label} holds Python objects (a pickled array, dtype {dtype}): expected plain numeric arrays, "
            "received an object array. lfd never unpickles data files; save it with a numeric dtype "
            "(np.save(path, np.asarray(x, dtype=float)))."
        )
    if dtype.names:
        raise DataError(
            f"{label} holds a structured (record) array with fields {list(dtype.names)}: expected a plain real "
            "numeric array of shape (n, C) or (N, n, C). Stack the fields as columns "
            "(np.column_stack([a[f] for f in a.dtype.names])) and name them with source.columns=[...]."
        )
    if dtype.kind == "c":
        raise DataError(
            f"{label} holds complex numbers (dtype {dtype}): expected real numbers (int, uint or float); lfd never "
            "drops an imaginary part. If the imaginary part is zero, save the real part (np.save(path, x.real))."
        )
    if dtype.kind not in _REAL_KINDS:
        words, fix = _KIND_WORDS.get(dtype.kind, (f"values of kind {dtype.kind!r}", "save a plain float array"))
        raise DataError(
            f"{label} holds {words} (dtype {dtype}): expected real numbers (int, uint or float) of shape (n, C) "
            f"or (N, n, C). {fix[0].upper()}{fix[1:]}."
        )


def _check(path: Path, key: str | None, header: Header) -> None:
    """Refuse a header whose dtype is not real numbers, or whose data is missing (truncated, forged)."""
    refuse_dtype(where(path, key), header.dtype)
    if header.nbytes > header.available:
        raise DataError(
            f"{where(path, key)} cannot be read as a numpy file: its header declares {header.what} "
            f"({header.nbytes} bytes) but only {max(header.available, 0)} bytes follow (a truncated or forged "
            "file). Expected the whole array. Re-export or re-download the file, or remove it from the folder."
        )


def _budget(path: Path, declared: Iterable[tuple[str | None, Header]]) -> None:
    """Refuse before loading when the arrays to read would exceed the bound, all together."""
    limit = limits.max_array_bytes()
    total = 0
    for key, header in declared:
        total += header.nbytes
        if total > limit:
            what = header.what if total == header.nbytes else f"{header.what}, {limits.human(total)} with the others"
            raise limits.too_big(where(path, key), what, total, path.stat().st_size, limit)


def load_npy(path: Path) -> np.ndarray:
    """The array of a ``.npy`` file, after its header has been checked (see the module docstring)."""
    size = path.stat().st_size
    try:
        with open(path, "rb") as fh:
            header = _header(fh, size)
    except DataError:
        raise
    except Exception as exc:  # a broken header: numpy raises ValueError, SyntaxError, ...
        raise corrupt(path, "a numpy file", exc) from exc
    _check(path, None, header)
    _budget(path, [(None, header)])
    try:
        with open(path, "rb") as fh:
            return np.lib.format.read_array(fh, allow_pickle=False)
    except Exception as exc:
        raise corrupt(path, "a numpy file", exc) from exc


class NpzArchive:
    """An ``.npz`` archive open for reading: its keys at once, its arrays one by one.

    Use as a context manager. ``keys`` are the member names without ``.npy``, in archive order,
    as :func:`numpy.load` names them.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self._zip = zipfile.ZipFile(path)
            infos = self._zip.infolist()
        except Exception as exc:  # BadZipFile, a forged central directory, ...
            raise corrupt(path, "a numpy .npz archive", exc) from exc
        self._members = {(i.filename[:-4] if i.filename.endswith(".npy") else i.filename): i for i in infos}
        self.keys = list(self._members)

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(self, *exc: object) -> None:
        self._zip.close()

    def header(self, key: str) -> Header:
        """The header of one member, read from its stream (a few KiB inflated at most)."""
        info = self._members[key]
        if not info.filename.endswith(".npy") or info.is_dir():
            raise DataError(
                f"File {str(self.path)!r} holds a member {info.filename!r} that is not a .npy array: expected an "
                "archive of arrays (np.savez), received other content. Remove the member, or save the arrays "
                "with np.savez(path, name=array)."
            )
        try:
            with self._zip.open(info) as fp:
                header = _header(fp, info.file_size)
        except Exception as exc:
            raise corrupt(self.path, f"a numpy .npz archive (member {info.filename!r})", exc) from exc
        _check(self.path, key, header)
        return header

    def load(self, keys: Sequence[str]) -> dict[str, np.ndarray]:
        """The arrays ``keys``, after every header has been checked and their total bounded."""
        headers = [(key, self.header(key)) for key in keys]
        _budget(self.path, headers)
        arrays = {}
        for key, _ in headers:
            try:
                with self._zip.open(self._members[key]) as fp:
                    arrays[key] = np.lib.format.read_array(fp, allow_pickle=False)
                    trailing = fp.read(1)  # at the member's end zipfile has checked its CRC-32
            except Exception as exc:  # a CRC or inflate error in the data
                raise corrupt(self.path, f"a numpy .npz archive (member {key!r})", exc) from exc
            if trailing:
                raise corrupt(self.path, "a numpy .npz archive", ValueError(f"member {key!r} goes on after its array"))
        return arrays
