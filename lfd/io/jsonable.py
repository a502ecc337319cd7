"""The one rule for the JSON lfd writes: strict JSON, NaN and infinities as ``null``.

``summary.json``, ``sweep.json``, the run log's and the recordings' JSON messages, the task
library's JSON columns and the exported datasets' metadata are all made by :func:`jsonable`
and written by :func:`dumps`:

- numpy arrays become lists, numpy scalars numbers, paths strings, tuples lists, dict keys strings;
- a NaN, ``inf`` or ``-inf`` (float or numpy float, alone or inside an array) becomes ``null``:
  JSON has neither (RFC 8259), and Python's ``json`` would write the non-JSON ``NaN``;
- any other value is written as its ``repr``, or, with ``strict=True``, refused with a
  ``TypeError`` naming its type (where a value must read back as it was stored: the library);
- :func:`dumps` writes with ``allow_nan=False``, so a non-finite number that bypassed
  :func:`jsonable` fails loudly instead of writing ``NaN``.
"""

from __future__ import annotations

import json
import math
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["jsonable", "dumps"]


def jsonable(value: Any, *, strict: bool = False) -> Any:
    """Plain JSON data for ``value`` (see the module docstring for the rule).

    Parameters
    ----------
    value
        Nested dicts, lists and tuples of numbers, strings, booleans, None, paths, numpy
        scalars and numpy arrays of any shape (``(n,)`` becomes a list, ``(n, m)`` a list of lists).
    strict
        Refuse (``TypeError``) a value of any other type instead of writing its ``repr``.

    Returns
    -------
    Any
        Data made of dict, list, str, int, float (finite), bool and None only.
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v, strict=strict) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, strict=strict) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # already plain JSON numbers, no need to walk them
        return jsonable(value.tolist(), strict=strict)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, PurePath):
        return str(value)
    if strict:
        raise TypeError(type(value).__name__)
    return repr(value)


def dumps(value: Any, *, strict: bool = False, indent: int | None = None, compact: bool = False) -> str:
    """Strict JSON text of ``value``: :func:`jsonable`, then ``json.dumps(..., allow_nan=False)``.

    ``compact`` drops the spaces after separators (the run log's messages); ``indent`` pretty-prints
    (the files a person reads: ``summary.json``, ``sweep.json``).
    """
    separators = (",", ":") if compact else None
    return json.dumps(jsonable(value, strict=strict), indent=indent, separators=separators, allow_nan=False)
