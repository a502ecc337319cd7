"""Files that are small on disk and huge once inflated, written the way an attacker would (streamed, never in memory).

Used by ``test_files_bombs.py`` (small ones, against a lowered bound) and by
``tests/bench/bench_readers_memory.py`` (the 512 MiB ones of issue 9, against the real bound).
"""

from __future__ import annotations

import io
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

_MB = 2**20


def npy_header(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    """The bytes of a version 1.0 ``.npy`` header declaring ``shape``."""
    header = {"descr": dtype, "fortran_order": False, "shape": shape}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue()


def npz_bomb(path: Path, nbytes: int, key: str = "a", extra: dict[str, np.ndarray] | None = None) -> Path:
    """An ``.npz`` whose member ``key`` is a float64 ``(nbytes // 56, 7)`` array of zeros, deflated.

    ``extra`` arrays are stored beside it (a tud_franka-looking archive, say). About 1 KiB on disk per MiB.
    """
    rows = nbytes // 56
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, array in (extra or {}).items():
            with zf.open(f"{name}.npy", "w") as fh:
                np.lib.format.write_array(fh, np.asarray(array), allow_pickle=False)
        with zf.open(f"{key}.npy", "w", force_zip64=True) as fh:
            fh.write(npy_header((rows, 7)))
            left = rows * 56
            zeros = bytes(min(_MB, left))
            while left > 0:
                fh.write(zeros[: min(_MB, left)])
                left -= min(_MB, left)
    return path


def npz_many(path: Path, n_members: int, nbytes_each: int) -> Path:
    """An ``.npz`` of ``n_members`` deflated zero arrays: each under a bound, together over it."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for k in range(n_members):
            with zf.open(f"m{k}.npy", "w") as fh:
                np.lib.format.write_array(fh, np.zeros((nbytes_each // 56, 7)), allow_pickle=False)
    return path


def npy_forged(path: Path, shape: tuple[int, ...], dtype: str = "<f8", data: bytes = b"") -> Path:
    """A ``.npy`` whose header declares ``shape`` but which holds only ``data`` after it."""
    path.write_bytes(npy_header(shape, dtype) + data)
    return path


def npz_forged(path: Path, shape: tuple[int, ...], key: str = "a") -> Path:
    """An ``.npz`` whose member header declares ``shape`` while the member holds the header alone."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(f"{key}.npy", npy_header(shape))
    return path


def _mat_tag(mdtype: int, nbytes: int) -> bytes:
    return struct.pack("<II", mdtype, nbytes)


def _padded(data: bytes) -> bytes:
    return data + bytes(-len(data) % 8)


def mat_bomb(path: Path, nbytes: int, name: str = "s") -> Path:
    """A v5 ``.mat`` file with one zlib-compressed variable ``name`` that inflates to about ``nbytes``.

    The variable is a 1x1 struct ``s`` with a ``Data0`` field of zeros ``(8, nbytes // 64)`` (the
    baxter_valve layout), or a plain double matrix when ``name`` is not ``"s"``. Streamed: never in memory.
    """
    cols = max(nbytes // 64, 1)
    body = cols * 64

    def matrix(flags_class: int, dims: tuple[int, int], array_name: bytes, rest: bytes, data_len: int) -> bytes:
        sub = _mat_tag(6, 8) + struct.pack("<II", flags_class, 0)  # miUINT32 array flags
        sub += _mat_tag(5, 8) + struct.pack("<ii", *dims)  # miINT32 dimensions
        sub += _mat_tag(1, len(array_name)) + _padded(array_name)  # miINT8 name
        return _mat_tag(14, len(sub) + len(rest) + data_len) + sub + rest

    if name == "s":
        field = b"Data0".ljust(8, b"\0")
        fields = struct.pack("<HHI", 5, 4, 8)  # a small miINT32 element: field names are 8 bytes long
        fields += _mat_tag(1, 8) + field
        inner = matrix(6, (8, cols), b"", b"", 8 + body)  # the double matrix, its data tag and data follow
        inner += _mat_tag(9, body)  # miDOUBLE
        head = matrix(2, (1, 1), b"s", fields, len(inner) + body)
        prefix = head + inner
    else:
        prefix = matrix(6, (8, cols), name.encode(), b"", 8 + body) + _mat_tag(9, body)
    deflater = zlib.compressobj(6)
    chunks = [deflater.compress(prefix)]
    zeros = bytes(_MB)
    left = body
    while left > 0:
        chunks.append(deflater.compress(zeros[: min(_MB, left)]))
        left -= min(_MB, left)
    chunks.append(deflater.flush())
    compressed = b"".join(chunks)
    header = b"MATLAB 5.0 MAT-file, written by lfd's tests".ljust(116, b" ") + bytes(8) + b"\x00\x01IM"
    path.write_bytes(header + _mat_tag(15, len(compressed)) + compressed)
    return path


def mat_bomb_beside(path: Path, nbytes: int) -> Path:
    """``path`` (a v5 ``.mat`` file) with a compressed double matrix ``x`` of about ``nbytes`` of zeros appended."""
    bomb = mat_bomb(path.with_name("x.mat"), nbytes, name="x").read_bytes()
    path.write_bytes(path.read_bytes() + bomb[128:])
    return path
