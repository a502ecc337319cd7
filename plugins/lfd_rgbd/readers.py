"""Point-cloud files: PCD (ascii, binary, binary_compressed) and PLY (ascii, binary little/big endian).

:func:`read_cloud` returns the x, y, z of every point as float64, shape ``(H, W, 3)`` for an
organized cloud (PCD with HEIGHT > 1) and ``(N, 3)`` otherwise; pixels without depth stay NaN.
binary_compressed PCD is LZF (liblzf's format, as PCL writes it), decompressed by
:func:`lzf_decompress` (numba, compiled once and cached). No Open3D is needed.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfd.errors import DataError

__all__ = ["read_cloud", "read_pcd", "read_ply", "lzf_decompress"]

_MAX_BYTES = 2_000_000_000
_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("I", 1): "i1"}
_PCD_TYPES.update({("I", 2): "i2", ("I", 4): "i4", ("U", 8): "u8", ("I", 8): "i8"})
_PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4"}
_PLY_TYPES.update({"float": "f4", "double": "f8", "int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2"})
_PLY_TYPES.update({"int32": "i4", "uint32": "u4", "float32": "f4", "float64": "f8"})


def _lzf_kernel():  # pragma: no cover - compiled
    from numba import njit

    @njit(cache=True)
    def kernel(src, out):  # liblzf's lzf_decompress; returns the bytes written, -1 on a damaged stream
        ip, op, n_in, n_out = 0, 0, src.shape[0], out.shape[0]
        while ip < n_in:
            ctrl = src[ip]
            ip += 1
            if ctrl < 32:  # a literal run of ctrl + 1 bytes
                length = ctrl + 1
                if ip + length > n_in or op + length > n_out:
                    return -1
                out[op : op + length] = src[ip : ip + length]
                ip += length
                op += length
            else:  # a back reference
                length = ctrl >> 5
                if length == 7:
                    if ip >= n_in:
                        return -1
                    length += src[ip]
                    ip += 1
                if ip >= n_in:
                    return -1
                ref = op - ((ctrl & 0x1F) << 8) - 1 - src[ip]
                ip += 1
                length += 2
                if ref < 0 or op + length > n_out:
                    return -1
                for k in range(length):  # byte by byte: the source may overlap the destination
                    out[op + k] = out[ref + k]
                op += length
        return op

    return kernel


_KERNEL = None
_COMPILE_ABOVE = 1 << 16  # smaller streams run the same kernel as plain Python (no compile)


def lzf_decompress(data: bytes, size: int) -> bytes:
    """Inflate an LZF stream to exactly ``size`` bytes; :class:`DataError` when it is damaged."""
    global _KERNEL
    if _KERNEL is None:
        _KERNEL = _lzf_kernel()
    out = np.empty(size, dtype=np.uint8)
    src = np.frombuffer(data, dtype=np.uint8)
    kernel = _KERNEL if size > _COMPILE_ABOVE else _KERNEL.py_func
    written = kernel(src.astype(np.int64) if kernel is not _KERNEL else src, out)
    if written != size:
        raise DataError(
            f"The LZF data of a binary_compressed PCD is damaged: expected {size} bytes inflated, received "
            f"{'a stream that overruns its bounds' if written < 0 else f'{written} bytes'}. Write the file again."
        )
    return out.tobytes()


def read_cloud(path: str | Path) -> np.ndarray:
    """The points of a ``.pcd`` or ``.ply`` file: ``(H, W, 3)`` organized or ``(N, 3)``, metres as stored."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"No point-cloud file at {path}: expected a .pcd or .ply file, received a missing path.")
    if path.stat().st_size > _MAX_BYTES:
        raise DataError(f"{path} is {path.stat().st_size} bytes: expected at most {_MAX_BYTES}. Downsample it.")
    suffix = path.suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path)
    if suffix == ".ply":
        return read_ply(path)
    raise DataError(f"{path} is not a point cloud lfd reads: expected a .pcd or .ply file, received {suffix!r}.")


def _header(raw: bytes, path: Path, end_key: bytes) -> tuple[list[str], int]:
    """Header lines (decoded) up to and including the one starting with ``end_key``, and the data offset."""
    lines: list[str] = []
    pos = 0
    while pos < len(raw) and len(lines) < 200:
        nl = raw.find(b"\n", pos)
        if nl < 0:
            break
        line = raw[pos:nl].decode("ascii", errors="replace").strip()
        pos = nl + 1
        lines.append(line)
        if line.lower().startswith(end_key.decode()):
            return lines, pos
    raise DataError(f"{path} has no complete header: expected a line starting with {end_key.decode()!r}.")


def read_pcd(path: Path) -> np.ndarray:
    """PCD v0.5-0.7: ascii, binary or binary_compressed; fields x, y, z required."""
    raw = path.read_bytes()
    lines, offset = _header(raw, path, b"data")
    head: dict[str, list[str]] = {}
    for line in lines:
        if line and not line.startswith("#"):
            key, *values = line.split()
            head[key.upper()] = values
    try:
        fields = head["FIELDS"]
        sizes = [int(s) for s in head["SIZE"]]
        kinds = head["TYPE"]
        counts = [int(c) for c in head.get("COUNT", ["1"] * len(fields))]
        width, height = int(head["WIDTH"][0]), int(head.get("HEIGHT", ["1"])[0])
        fmt = head["DATA"][0].lower()
        dtypes = [_PCD_TYPES[(k.upper(), s)] for k, s in zip(kinds, sizes)]
    except (KeyError, ValueError, IndexError) as exc:
        raise DataError(
            f"{path} has a damaged PCD header ({exc!r}): expected FIELDS, SIZE, TYPE, WIDTH and DATA lines."
        ) from None
    if not {"x", "y", "z"} <= set(fields):
        raise DataError(f"{path} has no x, y, z fields: expected them in FIELDS, received {fields}.")
    n = width * height
    dtype = np.dtype([(f, d, (c,)) if c > 1 else (f, d) for f, d, c in zip(fields, dtypes, counts)])
    body = raw[offset:]
    if fmt == "ascii":
        table = np.loadtxt(body.decode("ascii", errors="replace").splitlines(), ndmin=2, dtype=np.float64)
        columns = {f: int(np.sum(counts[: fields.index(f)])) for f in "xyz"}
        if table.shape[0] != n or table.shape[1] < sum(counts):
            raise DataError(f"{path} holds {table.shape} values: expected {n} rows of {sum(counts)}.")
        xyz = np.stack([table[:, columns[f]] for f in "xyz"], axis=1)
    elif fmt == "binary":
        if len(body) < n * dtype.itemsize:
            raise DataError(f"{path} is cut short: expected {n * dtype.itemsize} data bytes, received {len(body)}.")
        rec = np.frombuffer(body, dtype=dtype, count=n)
        xyz = np.stack([rec[f].astype(np.float64) for f in "xyz"], axis=1)
    elif fmt == "binary_compressed":
        if len(body) < 8:
            raise DataError(f"{path} is cut short: expected the compressed and raw sizes after DATA.")
        packed, size = struct.unpack("<II", body[:8])
        if size != n * dtype.itemsize:
            raise DataError(f"{path} says {size} raw bytes: expected {n * dtype.itemsize} for {n} points.")
        flat = lzf_decompress(body[8 : 8 + packed], size)
        # binary_compressed stores each field as one contiguous column
        xyz_cols, start = {}, 0
        for f, d, c in zip(fields, dtypes, counts):
            step = np.dtype(d).itemsize * c * n
            if f in "xyz":
                xyz_cols[f] = np.frombuffer(flat[start : start + step], dtype=d).astype(np.float64)
            start += step
        xyz = np.stack([xyz_cols[f] for f in "xyz"], axis=1)
    else:
        raise DataError(f"{path} has DATA {fmt!r}: expected ascii, binary or binary_compressed.")
    return xyz.reshape(height, width, 3) if height > 1 else xyz


@dataclass
class _Element:
    name: str
    count: int
    properties: list[tuple[str, str]]


def read_ply(path: Path) -> np.ndarray:
    """PLY: ascii, binary_little_endian or binary_big_endian; the vertex element's x, y, z."""
    raw = path.read_bytes()
    if not raw.startswith(b"ply"):
        raise DataError(f"{path} is not a PLY file: expected it to start with 'ply'.")
    lines, offset = _header(raw, path, b"end_header")
    fmt = ""
    elements: list[_Element] = []
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            fmt = words[1]
        elif words[0] == "element" and len(words) > 2:
            elements.append(_Element(words[1], int(words[2]) if words[2].isdigit() else -1, []))
        elif words[0] == "property" and elements and len(words) > 2:
            elements[-1].properties.append((words[-1], "list" if words[1] == "list" else words[1]))
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None or vertex.count < 0 or not {"x", "y", "z"} <= {p[0] for p in vertex.properties}:
        raise DataError(f"{path} has no vertex element with x, y, z: expected 'property float x' and so on.")
    names = [p[0] for p in vertex.properties]
    if fmt == "ascii":
        text = raw[offset:].decode("ascii", errors="replace").splitlines()
        table = np.loadtxt(text[: vertex.count], ndmin=2, dtype=np.float64)
        return np.stack([table[:, names.index(f)] for f in "xyz"], axis=1)
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        raise DataError(f"{path} has format {fmt!r}: expected ascii, binary_little_endian or binary_big_endian.")
    order = "<" if fmt == "binary_little_endian" else ">"
    for e in elements:
        if e is vertex:
            break
        if e.count and e.properties:  # an element before the vertices
            raise DataError(f"{path} stores {e.name!r} before its vertices: expected the vertex element first.")
    if any(kind not in _PLY_TYPES for _, kind in vertex.properties):
        raise DataError(f"{path} has a list or unknown property in its vertices: expected scalar properties only.")
    dtype = np.dtype([(name, order + _PLY_TYPES[kind]) for name, kind in vertex.properties])
    body = raw[offset:]
    if len(body) < vertex.count * dtype.itemsize:
        raise DataError(f"{path} is cut short: expected {vertex.count * dtype.itemsize} vertex bytes.")
    rec = np.frombuffer(body, dtype=dtype, count=vertex.count)
    return np.stack([rec[f].astype(np.float64) for f in "xyz"], axis=1)
