"""MATLAB ``.mat`` files read with a bound: sizes first, then ``scipy.io.loadmat`` of one variable.

Before anything is inflated:

- the version is read (:func:`scipy.io.matlab.matfile_version`): v7.3 files are HDF5, which
  scipy does not read, and are refused with the way to re-save them;
- the variables are listed from their headers: for v5/v7 files by :func:`variables`, which
  inflates no more than 4 KiB of each zlib-compressed variable (``scipy.io.whosmat`` inflates
  a whole 128 KiB compressed block, up to 128 MiB, to read a header); for v4 files, which are
  never compressed, by ``scipy.io.whosmat``. A file of another layout is refused there;
- the file's data is measured (:func:`inflated_size`): every top-level element's size is read
  from its tag, and compressed elements (MATLAB's default since v7) are inflated into a
  counter, a megabyte at a time and never kept, stopping at the bound; a v4 file's size on
  disk is its size in memory.

Then the variable's structure is walked (:mod:`lfd_files.matcheck`: scipy's reader would crash
the process on some broken files), and ``scipy.io.loadmat(path, variable_names=[name])`` reads
only the variable the layout needs.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np

from lfd.errors import DataError
from lfd_files import limits
from lfd_files.matcheck import check_variable
from lfd_files.npyfile import corrupt

_MI_INT8, _MI_INT32, _MI_UINT32, _MI_MATRIX, _MI_COMPRESSED = 1, 5, 6, 14, 15
_CLASS_NAMES = "cell struct object char sparse double single int8 uint8 int16 uint16 int32 uint32 int64 uint64"
_CLASSES = dict(enumerate((*_CLASS_NAMES.split(), "function", "opaque"), start=1))  # MATLAB's mxClassID
_CHUNK = 2**16  # compressed bytes read at a time
_OUT = 2**20  # inflated bytes produced at a time (counted, then dropped)
_HEAD = 4096  # inflated bytes enough for a variable's flags, dimensions and name


def _inflate(fh: IO[bytes], nbytes: int, budget: int, keep: bool = False) -> tuple[int, bytes]:
    """Inflate ``nbytes`` of zlib data from ``fh``, stopping once past ``budget``.

    Returns ``(bytes inflated, the inflated bytes themselves if keep else b"")``; with ``keep``,
    output comes 4 KiB at a time, otherwise 1 MiB at a time, counted and dropped.
    """
    inflater = zlib.decompressobj()
    step = _HEAD if keep else _OUT
    total, left, kept = 0, nbytes, []
    try:
        while left > 0 and not inflater.eof:
            data = fh.read(min(_CHUNK, left))
            if not data:
                break
            left -= len(data)
            while data and not inflater.eof:
                out = inflater.decompress(data, step)
                total += len(out)
                if keep:
                    kept.append(out)
                if total > budget:
                    return total, b"".join(kept)
                data = inflater.unconsumed_tail
    except zlib.error:  # broken data: scipy reports it when it loads the file
        pass
    return total, b"".join(kept)


def _elements(fh: IO[bytes]) -> Iterator[tuple[str, int, int]]:
    """``(endian, mdtype, nbytes)`` of each top-level element of a v5 file, ``fh`` at its data."""
    head = fh.read(128)
    endian = "<" if head[126:128] == b"IM" else ">"
    position = 128
    while True:
        fh.seek(position)
        tag = fh.read(8)
        if len(tag) < 8:
            return
        mdtype, nbytes = struct.unpack(endian + "II", tag)
        if mdtype >> 16:  # a small data element: not a variable, scipy judges the file
            return
        yield endian, mdtype, nbytes
        position += 8 + nbytes


def _sub(buf: bytes, at: int, endian: str) -> tuple[int, bytes, int]:
    """One sub-element of a matrix: ``(mdtype, data, next offset)`` (small elements included)."""
    (word,) = struct.unpack_from(endian + "I", buf, at)
    if word >> 16:  # small element: type and size in one word, data in the next 4 bytes
        return word & 0xFFFF, buf[at + 4 : at + 4 + (word >> 16)], at + 8
    mdtype, n = struct.unpack_from(endian + "II", buf, at)
    if at + 8 + n > len(buf) and mdtype != _MI_INT8:
        raise ValueError(f"a variable header is cut short ({len(buf)} bytes)")
    return mdtype, buf[at + 8 : at + 8 + n], at + 8 + n + (-n % 8)


def variables(path: Path) -> list[tuple[str, tuple[int, ...], str]]:
    """``(name, shape, class)`` of every variable of a v5/v7 file, as ``scipy.io.whosmat`` lists them."""
    found = []
    with open(path, "rb") as fh:
        for endian, mdtype, nbytes in _elements(fh):
            if mdtype == _MI_COMPRESSED:
                head = _inflate(fh, nbytes, _HEAD, keep=True)[1]
                if struct.unpack_from(endian + "I", head)[0] != _MI_MATRIX:
                    raise ValueError("a compressed element that is not a matrix")
                head = head[8:]
            elif mdtype == _MI_MATRIX:
                head = fh.read(min(nbytes, _HEAD))
            else:
                raise ValueError(f"a top-level element of type {mdtype}, expected a matrix")
            kind, flags, at = _sub(head, 0, endian)
            kind_dims, dims, at = _sub(head, at, endian)
            kind_name, name, at = _sub(head, at, endian)
            if (kind, kind_dims, kind_name) != (_MI_UINT32, _MI_INT32, _MI_INT8):
                raise ValueError("a variable header without array flags, dimensions and name")
            shape = struct.unpack(endian + f"{len(dims) // 4}i", dims)
            word = struct.unpack_from(endian + "I", flags)[0]
            mclass = "logical" if word & 0x200 else _CLASSES.get(word & 0xFF, "unknown")
            found.append((name.decode("latin1") or "__function_workspace__", tuple(shape), mclass))
    return found


def variable_bytes(path: Path, index: int, budget: int) -> tuple[bytes, str]:
    """The ``index``-th variable's miMATRIX element, inflated (at most ``budget`` bytes), and the byte order."""
    with open(path, "rb") as fh:
        for k, (endian, mdtype, nbytes) in enumerate(_elements(fh)):
            if k < index:
                continue
            if mdtype == _MI_COMPRESSED:
                return zlib.decompressobj().decompress(fh.read(nbytes), budget), endian
            return struct.pack(endian + "II", mdtype, nbytes) + fh.read(nbytes), endian
    raise ValueError(f"variable {index} is missing from the file")


def inflated_size(path: Path, budget: int) -> tuple[int, bool]:
    """The bytes a v5/v7 file's elements take once inflated; ``(total, stopped_at_budget)``."""
    total = 0
    with open(path, "rb") as fh:
        for _, mdtype, nbytes in _elements(fh):
            total += _inflate(fh, nbytes, budget - total)[0] if mdtype == _MI_COMPRESSED else nbytes
            if total > budget:
                break
    return total, total > budget


def load_variable(path: Path, name: str, layout: str) -> np.ndarray:
    """The variable ``name`` of a ``.mat`` file, read within the bound.

    Parameters
    ----------
    path : Path
    name : str
        The variable the layout needs (``"s"``).
    layout : str
        How the variable must look, for the message when it is missing (``"a struct array 's' with a
        'Data0' field (the baxter_valve layout)"``).
    """
    import scipy.io  # heavy: only when a .mat file is read
    from scipy.io.matlab import matfile_version

    try:
        major, _ = matfile_version(str(path))
        found = [] if major >= 2 else variables(path) if major == 1 else scipy.io.whosmat(str(path))
    except Exception as exc:  # scipy raises several types for foreign bytes
        raise corrupt(path, "a MATLAB .mat file", exc) from exc
    if major >= 2:
        raise DataError(
            f"File {str(path)!r} is a MATLAB v7.3 file (HDF5): expected a v5/v7 .mat file, which is what scipy "
            "reads. Re-save it from MATLAB with save(file, '-v7'), or export the demonstrations as CSV."
        )
    ours = [v for v in found if v[0] == name]
    if not ours or ours[0][2] != "struct":
        keys = sorted(v[0] for v in found if not v[0].startswith("__"))
        kinds = ", ".join(f"{v[0]!r}: {v[2]} {'x'.join(map(str, v[1]))}" for v in found if v[0] in keys)
        raise DataError(
            f"File {str(path)!r} has an unknown .mat layout: expected {layout}, received variables {keys}"
            f"{f' ({kinds})' if kinds else ' (none)'}. Export the demonstrations as CSV (t, x, y, z, qx, qy, qz, qw) "
            "or as a numpy array."
        )
    limit = limits.max_array_bytes()
    size = path.stat().st_size
    total, over = inflated_size(path, limit) if major == 1 else (size, size > limit)
    if over:
        raise limits.too_big(f"File {str(path)!r}", "MATLAB variables", total, size, limit, at_least=major == 1)
    try:
        if major == 1:  # scipy's v5 reader would crash on some broken structures: walk them first
            check_variable(*variable_bytes(path, found.index(ours[0]), limit))
        return scipy.io.loadmat(str(path), variable_names=[name])[name]
    except Exception as exc:
        raise corrupt(path, "a MATLAB .mat file", exc) from exc
