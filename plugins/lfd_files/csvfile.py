"""The CSV layout most users have: one recording per file, a header naming the columns.

.. code-block:: text

    t,x,y,z,qx,qy,qz,qw,gripper
    0.00,0.40,0.10,0.30,0,0,0,1,0
    0.01,0.40,0.10,0.29,0,0,0,1,0

Rules:

- The delimiter is ``,`` (``;`` or a tab when the first line has no comma). Blank lines
  and lines starting with ``#`` are skipped.
- The first line is the header when any of its fields is not a number; the header
  decides the column order (names are stripped and lower-cased; see
  :mod:`lfd_files.tables` for the names). Without a header the columns are
  ``x, y, z, qx, qy, qz, qw``, or the source's ``columns`` option.
- An ``arm`` column (``left``/``right``) makes it the long format: the rows of both
  arms interleave and are split by it, each arm keeping its rows' order.
- Columns named ``_<anything>`` may hold any text; they are skipped.
- ``gripper`` cells may be ``1``/``0`` or ``true``/``false``; an empty cell is NaN
  (reported by the validation with its sample number).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lfd.errors import DataError
from lfd.types import ARMS
from lfd_files.tables import Table

_DEFAULT = ("x", "y", "z", "qx", "qy", "qz", "qw")
_WORDS = {"true": 1.0, "false": 0.0, "": float("nan")}


def _number(text: str) -> float | None:
    """The cell as a float, or None when it is not a number."""
    text = text.strip()
    if text.lower() in _WORDS:
        return _WORDS[text.lower()]
    try:
        return float(text)
    except ValueError:
        return None


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    """``(line number, cells)`` of every non-blank, non-comment line."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (UnicodeDecodeError, OSError) as exc:
        raise DataError(
            f"File {str(path)!r} cannot be read as CSV text: expected UTF-8 text, received an error "
            f"({type(exc).__name__}: {exc}). Export it as a UTF-8 CSV file."
        ) from exc
    numbered = enumerate(text.splitlines(), start=1)
    lines = [(i, line) for i, line in numbered if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        return []
    first = lines[0][1]
    delimiter = "," if "," in first else ";" if ";" in first else "\t" if "\t" in first else ","
    reader = csv.reader([line for _, line in lines], delimiter=delimiter)
    return [(number, cells) for (number, _), cells in zip(lines, reader)]


def read_csv(path: Path, columns: Sequence[str] | None) -> list[Table]:
    """Read one CSV recording (both arms when it has an ``arm`` column).

    Parameters
    ----------
    path : Path
    columns : list of str, optional
        Names replacing the header (or naming the columns of a header-less file).

    Returns
    -------
    list of Table
        One table; ``data`` (n, C) holds every column but ``arm``.
    """
    rows = _rows(path)
    has_header = bool(rows) and any(_number(cell) is None for cell in rows[0][1])
    body = rows[1:] if has_header else rows
    if not body:
        raise DataError(
            f"File {str(path)!r} (csv) has no samples: expected a header line and one line per sample, "
            f"received {'only a header' if has_header else 'an empty file'}. Remove the file or fill it."
        )
    header = [c.strip().lower() for c in rows[0][1]] if has_header else list(_DEFAULT)
    names = [c.strip().lower() for c in columns] if columns is not None else header
    width = len(body[0][1]) if not has_header else len(header)
    if len(names) != width:
        raise DataError(
            f"File {str(path)!r} (csv) has {width} columns but {len(names)} names: expected one name per column, "
            f"received {names}. Pass source.columns=[...] with {width} names, or add a header line "
            "such as t,x,y,z,qx,qy,qz,qw."
        )
    arm_at = names.index("arm") if "arm" in names else None
    values = np.empty((len(body), width), dtype=np.float64)
    arms = []
    for r, (number, cells) in enumerate(body):
        if len(cells) != width:
            raise DataError(
                f"File {str(path)!r} (csv), line {number} (sample {r}) has {len(cells)} fields: expected {width} "
                f"like the header {names}, received {cells}. Fix or remove that line."
            )
        for c, cell in enumerate(cells):
            if c == arm_at:
                arm = cell.strip().lower()
                if arm not in ARMS:
                    raise DataError(
                        f"File {str(path)!r} (csv), line {number} (sample {r}) names arm {cell!r}: expected one "
                        f"of {list(ARMS)}, received {cell!r}. Fix the arm column."
                    )
                arms.append(arm)
                continue
            number_value = float("nan") if names[c].startswith("_") else _number(cell)  # skipped: any text
            if number_value is None:
                raise DataError(
                    f"File {str(path)!r} (csv), line {number} (sample {r}), column {names[c]!r} holds {cell!r}: "
                    "expected a number. Fix the cell, or check that the delimiter is ',' and that the "
                    "first line is the only header line."
                )
            values[r, c] = number_value
    keep = [c for c in range(width) if c != arm_at]
    return [
        Table(
            path.name,
            str(path),
            "csv",
            0,
            [names[c] for c in keep],
            values[:, keep],
            np.array(arms) if arm_at is not None else None,
        )
    ]
