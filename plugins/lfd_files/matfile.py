"""MATLAB ``.mat`` files read with a bound: sizes first, then ``scipy.io.loadmat`` of one variable.

Before anything is inflated:

- the version is read (:func:`scipy.io.matlab.matfile_version`): v7.3 files are HDF5, which
  scipy does not read, and are refused with the way to re-save them;
- the variables are listed from their headers: for v5/v7 files by :func:`variables`, which
  inflates no more than 4 KiB of each zlib-compressed variable (``scipy.io.whosmat`` inflates
  a whole 128 KiB compressed block, up to 128 MiB, to read a header); for v4 files, which are
  never compressed, by ``scipy.io.whosmat``. A file of another layout is refused there;
- the one variable the layout needs is sized from its declaration (the matrix tag at the start
  of its inflated data) against :func:`lfd_files.limits.max_array_bytes`, then inflated, at
  most to its declared size (:func:`variable_bytes`); the file's other variables are never
  inflated.

Its structure is then walked (:mod:`lfd_files.matcheck`: scipy's reader would crash the process
on some broken files), and ``scipy.io.loadmat`` reads exactly those checked bytes, handed to it
as an uncompressed in-memory file of that one variable (so the file cannot change in between).
"""

from __future__ import annotations

import io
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
_OUT = 2**20  # inflated bytes produced per call
_HEAD = 4096  # inflated bytes enough for a variable's flags, dimensions and name


def _inflate(fh: IO[bytes], nbytes: int, want: int) -> bytes:
    """The first ``want`` bytes (at most) that ``nbytes`` of zlib data at ``fh`` inflate to."""
    inflater = zlib.decompressobj()
    out: list[bytes] = []
    got, left = 0, nbytes
    while left > 0 and got < want and not inflater.eof:
        data = fh.read(min(_CHUNK, left))
        if not data:
            break
        left -= len(data)
        while data and got < want and not inflater.eof:
            piece = inflater.decompress(data, min(_OUT, want - got))  # never unbounded: want - got > 0
            out.append(piece)
            got += len(piece)
            data = inflater.unconsumed_tail
    return b"".join(out)


def _elements(fh: IO[bytes]) -> Iterator[tuple[str, int, int]]:
    """``(endian, mdtype, nbytes)`` of each top-level element of a v5 file, ``fh`` at its data."""
    fh.seek(0)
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
                head = _inflate(fh, nbytes, _HEAD)
                if len(head) < 8 or struct.unpack_from(endian + "I", head)[0] != _MI_MATRIX:
                    raise ValueError("a compressed element that is not a matrix")
                head = head[8:]
            elif mdtype == _MI_MATRIX:
                head = fh.read(min(nbytes, _HEAD))
            else:
                raise ValueError(f"a top-level element of type {mdtype}, expected a matrix")
            kind, flags, at = _sub(head, 0, endian)
            word = struct.unpack_from(endian + "I", flags)[0] if kind == _MI_UINT32 and len(flags) == 8 else 0
            mclass = "logical" if word & 0x200 else _CLASSES.get(word & 0xFF, "unknown")
            kind_dims, dims = (_MI_INT32, b"") if mclass == "opaque" else _sub(head, at, endian)[:2]
            at = at if mclass == "opaque" else _sub(head, at, endian)[2]
            kind_name, name, at = _sub(head, at, endian)
            if (kind, kind_dims, kind_name) != (_MI_UINT32, _MI_INT32, _MI_INT8):
                raise ValueError("a variable header without array flags, dimensions and name")
            shape = struct.unpack(endian + f"{len(dims) // 4}i", dims)
            found.append((name.decode("latin1") or "__function_workspace__", tuple(shape), mclass))
    return found


def variable_bytes(path: Path, index: int, name: str, limit: int) -> tuple[bytes, bytes]:
    """``(file header, element)``: the 128-byte header and the ``index``-th variable's miMATRIX element.

    The element is inflated no further than the size its matrix tag declares, and that size must
    be within ``limit``; a compressed bomb is refused after inflating 8 bytes of it.
    """
    with open(path, "rb") as fh:
        header = fh.read(128)
        for k, (endian, mdtype, nbytes) in enumerate(_elements(fh)):
            if k < index:
                continue
            start = fh.tell()
            tag = _inflate(fh, nbytes, 8) if mdtype == _MI_COMPRESSED else struct.pack(endian + "II", mdtype, nbytes)
            declared = struct.unpack(endian + "II", tag)[1] + 8 if len(tag) == 8 else 0
            if declared > limit:
                raise limits.too_big(
                    f"File {str(path)!r}, variable {name!r},", "a MATLAB matrix", declared, path.stat().st_size, limit
                )
            fh.seek(start)
            return header, _inflate(fh, nbytes, declared) if mdtype == _MI_COMPRESSED else tag + fh.read(nbytes)
    raise ValueError(f"variable {name!r} is missing from the file")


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
    try:
        if major == 0:  # v4 files hold plain matrices only, never the struct a layout needs
            raise ValueError("a v4 file that lists a struct")
        header, element = variable_bytes(path, found.index(ours[0]), name, limits.max_array_bytes())
        check_variable(element, "<" if header[126:128] == b"IM" else ">")
        # the checked bytes alone, as an uncompressed file without a subsystem (bytes 116-124)
        single = io.BytesIO(header[:116] + bytes(8) + header[124:128] + element)
        return scipy.io.loadmat(single)[name]
    except DataError:
        raise
    except Exception as exc:
        raise corrupt(path, "a MATLAB .mat file", exc) from exc
