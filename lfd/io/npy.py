"""``.npy`` bytes read without trusting them: the header is checked before any array is made.

``np.load`` on bytes from a file that lfd did not write can fail in many raw ways
(a bad magic, a header that does not parse, a shape whose product overflows, data
shorter than the shape says) and allocates the array the header declares before it
knows whether the data are there. :func:`read_npy` parses the header itself, accepts
only plain numeric dtypes (bool, integers, floats: no objects, so nothing is ever
unpickled, no complex, no strings, no structured records), requires the data to be
exactly ``prod(shape) * itemsize`` bytes, and only then makes the array: so memory
never exceeds the size of the bytes given. Every problem is one :class:`DataError`.
"""

from __future__ import annotations

import io
import math

import numpy as np
from numpy.lib import format as npformat

from lfd.errors import DataError

__all__ = ["NPY_KINDS", "NPY_MAX_HEADER_BYTES", "npy_bytes", "read_npy"]

NPY_KINDS = "biuf"  # bool, signed and unsigned integers, floats
NPY_MAX_HEADER_BYTES = 10_000  # numpy's own default limit for headers


def npy_bytes(array: np.ndarray) -> bytes:
    """``.npy`` bytes of ``array`` (exact dtype and values, C order, no pickle)."""
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return buf.getvalue()


def read_npy(data: bytes, what: str = "the array") -> np.ndarray:
    """The array in the ``.npy`` bytes ``data`` (a writable copy in native byte order).

    Parameters
    ----------
    data : bytes
    what : str
        Names the array in messages, e.g. ``"Recording file 'x.mcap': the array 'arms/left/t.npy'"``.

    Raises
    ------
    DataError
        When ``data`` is not a plain numeric ``.npy`` array whose size matches its header.
    """
    fix = "Re-copy or re-record the file; lfd writes these arrays itself with numpy.save."
    buf = io.BytesIO(data)
    try:
        version = npformat.read_magic(buf)
        if version == (1, 0):
            shape, fortran, dtype = npformat.read_array_header_1_0(buf, max_header_size=NPY_MAX_HEADER_BYTES)
        elif version == (2, 0):
            shape, fortran, dtype = npformat.read_array_header_2_0(buf, max_header_size=NPY_MAX_HEADER_BYTES)
        else:
            raise ValueError(f"unsupported .npy format version {version}")
    except Exception as exc:  # numpy's header parser raises ValueError, SyntaxError, tokenize.TokenError, ...
        raise DataError(
            f"{what} is not a readable .npy array ({type(exc).__name__}: {str(exc)[:200]}): expected numpy's .npy "
            f"format 1.0 or 2.0, received {len(data)} bytes starting with {bytes(data[:16])!r}. {fix}"
        ) from exc
    if dtype.hasobject or dtype.kind not in NPY_KINDS or dtype.fields is not None or dtype.subdtype is not None:
        raise DataError(
            f"{what} has the dtype {dtype.str!r}: expected a plain bool, integer or float array, received "
            f"{dtype} (lfd never reads object, complex, string or structured arrays). {fix}"
        )
    if not all(isinstance(d, int) and d >= 0 for d in shape):
        raise DataError(
            f"{what} is not a readable .npy array: expected a shape of sizes >= 0, received the shape {shape!r}. {fix}"
        )
    count = math.prod(shape)
    expected = count * dtype.itemsize
    have = len(data) - buf.tell()
    if have != expected:
        raise DataError(
            f"{what} does not hold the data its header declares: expected {expected} bytes for shape "
            f"{tuple(shape)} of {dtype}, received {have} bytes. {fix}"
        )
    flat = np.frombuffer(data, dtype=dtype, count=count, offset=buf.tell())
    out = flat.reshape(shape, order="F" if fortran else "C")
    return np.array(out, dtype=dtype.newbyteorder("="), order="K", copy=True)
