"""MATLAB ``.mat`` files read with a bound: sizes first, then ``scipy.io.loadmat`` of one variable.

Before anything is inflated:

- the version is read (:func:`scipy.io.matlab.matfile_version`): v7.3 files are HDF5, which
  scipy does not read, and are refused with the way to re-save them;
- the variables are listed (:func:`scipy.io.whosmat`, which reads their headers only), so a
  file of another layout is refused without loading it;
- the file's data is measured: for a v5/v7 file every top-level element's size is read from
  its tag, and zlib-compressed elements (MATLAB's default since v7) are inflated into a
  counter, a megabyte at a time and never kept, stopping at the bound; v4 files hold their
  data uncompressed, so their size on disk is their size in memory.

Then ``scipy.io.loadmat(path, variable_names=[name])`` reads only the variable the layout needs.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import IO

import numpy as np

from lfd.errors import DataError
from lfd_files import limits
from lfd_files.npyfile import corrupt

_MI_COMPRESSED = 15
_CHUNK = 2**16  # compressed bytes read at a time
_OUT = 2**20  # inflated bytes produced at a time (counted, then dropped)


def _inflated(fh: IO[bytes], nbytes: int, budget: int) -> int:
    """Bytes that ``nbytes`` of zlib data inflate to, counting no further than ``budget`` + 1 MiB."""
    inflater = zlib.decompressobj()
    total, left = 0, nbytes
    try:
        while left > 0 and not inflater.eof:
            data = fh.read(min(_CHUNK, left))
            if not data:
                break
            left -= len(data)
            while data and not inflater.eof:
                total += len(inflater.decompress(data, _OUT))
                data = inflater.unconsumed_tail
                if total > budget:
                    return total
    except zlib.error:  # broken data: scipy reports it when it loads the file
        pass
    return total


def inflated_size(path: Path, budget: int) -> tuple[int, bool]:
    """The bytes a v5/v7 file's elements take once inflated; ``(total, stopped_at_budget)``."""
    with open(path, "rb") as fh:
        head = fh.read(128)
        endian = "<" if head[126:128] == b"IM" else ">"
        position, total = 128, 0
        while total <= budget:
            fh.seek(position)
            tag = fh.read(8)
            if len(tag) < 8:
                break
            mdtype, nbytes = struct.unpack(endian + "II", tag)
            if mdtype >> 16:  # a small data element: not a variable, scipy judges the file
                break
            total += _inflated(fh, nbytes, budget - total) if mdtype == _MI_COMPRESSED else nbytes
            position += 8 + nbytes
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
        variables = scipy.io.whosmat(str(path)) if major < 2 else []
    except Exception as exc:  # scipy raises several types for foreign bytes
        raise corrupt(path, "a MATLAB .mat file", exc) from exc
    if major >= 2:
        raise DataError(
            f"File {str(path)!r} is a MATLAB v7.3 file (HDF5): expected a v5/v7 .mat file, which is what scipy "
            "reads. Re-save it from MATLAB with save(file, '-v7'), or export the demonstrations as CSV."
        )
    found = [v for v in variables if v[0] == name]
    if not found or found[0][2] != "struct":
        keys = sorted(v[0] for v in variables if not v[0].startswith("__"))
        raise DataError(
            f"File {str(path)!r} has an unknown .mat layout: expected {layout}, received variables {keys}. "
            "Export the demonstrations as CSV (t, x, y, z, qx, qy, qz, qw) or as a numpy array."
        )
    limit = limits.max_array_bytes()
    size = path.stat().st_size
    total, over = inflated_size(path, limit) if major == 1 else (size, size > limit)
    if over:
        raise limits.too_big(f"File {str(path)!r}", "MATLAB variables", total, size, limit, at_least=major == 1)
    try:
        return scipy.io.loadmat(str(path), variable_names=[name])[name]
    except Exception as exc:
        raise corrupt(path, "a MATLAB .mat file", exc) from exc
